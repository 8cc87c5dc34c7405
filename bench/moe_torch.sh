#!/bin/sh
# The motion generator's training step in PyTorch on this machine
# (bench/moe_torch.py), next to bench_moe's figures; skipped when PyTorch is
# not installed. PyTorch comes from the distribution (python3-torch), so the
# system interpreter is tried after the first python3 on PATH.
# Usage: bench/moe_torch.sh [BUILD]   (BUILD unused; run.sh passes it)
for py in ${PYTHON:-python3} /usr/bin/python3; do
  if "$py" -c 'import torch' 2>/dev/null; then
    exec "$py" bench/moe_torch.py "${MOE_TORCH_STEPS:-2}"
  fi
done
echo "moe_torch: skipped: python3-torch not installed"
