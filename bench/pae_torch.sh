#!/bin/sh
# The PAE's training step in PyTorch on this machine (bench/pae_torch.py), next
# to bench_pae's figures; skipped when PyTorch is not installed. PyTorch comes
# from the distribution (python3-torch), so the system interpreter is tried
# after the first python3 on PATH (which may be a virtualenv without it).
# Usage: bench/pae_torch.sh [BUILD]   (BUILD unused; run.sh passes it)
for py in ${PYTHON:-python3} /usr/bin/python3; do
  if "$py" -c 'import torch' 2>/dev/null; then
    exec "$py" bench/pae_torch.py 5
  fi
done
echo "pae_torch: skipped: python3-torch not installed"
