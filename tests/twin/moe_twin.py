#!/usr/bin/env python3
"""PyTorch twin of phasegest's motion generator (SPEC section 7, "mixture of experts").

Written from the specification, independently of the C code, it builds the
generator in float32 with torch's own layers (Linear, BatchNorm1d, GRU,
softmax, autograd) at a small size and exports golden files that
tests/test_moe_twin.c compares with the C model (lib/models/moe/pg_moe.h):

  weights   w_<name>.npy     the parameters, 2-D (first dim, rest); w_encoder.rnn.npy
                             is the GRU's tensors concatenated in torch's flat order
                             (weight_ih_l0, weight_hh_l0, bias_ih_l0, bias_hh_l0,
                             the same for _reverse, then layer 1)
  inputs    state.npy [B, S]  control.npy [B, W*Cc]  phase.npy [B, GI]  target.npy [B, OUT]
  outputs   out.npy [B, OUT]  xc.npy [B, XC]  alpha.npy [B, K]  loss.npy [1]
  grads     g_<name>.npy     d loss / d parameter, same shapes as w_<name>
  stats     s_<name>.npy     batch-norm running statistics after that training forward
  training  data_*.npy       two batches (the first is the one above), used in turn
            train_losses.npy [10] losses of 10 Adam steps (lr 1e-3), continuing from
                             the state above (running statistics included)
            eval_out.npy     [B, OUT] inference-mode prediction of batch 0 afterwards
            meta.json        sizes and settings

Model (the reference's modules, FineMotion src/mann/model.py, by their names):
  encoder.highway.l (l = 0..2): Linear(-> E) -> BatchNorm1d(W) over the
      [B, W, E] tensor (window positions as channels) -> ReLU -> Dropout
  encoder.rnn: GRU(E, E, 2 layers, bidirectional, batch_first), read at W // 2
  encoder.batch_norm: BatchNorm1d(2E) -> ReLU -> Dropout -> encoder.out: Linear(2E, XC)
  gating.model: Dropout, Linear(GI, GH), ELU, Dropout, Linear(GH, GH), ELU,
      Dropout, Linear(GH, K), Softmax
  motion: [state, X^C] -> Dropout -> E1 -> ELU -> Dropout -> E2 -> ELU -> Dropout -> E3,
      E(x, a) = sum_i a_i (x W_i + b_i), W [K, in, out] ~ U(+-sqrt(6/(in out))),
      b [K, 1, out] ~ U(+-sqrt(6/out))
Dropout rates are 0 here so that both sides see the same function; batch
norms run in training mode (batch statistics, running statistics updated with
momentum 0.1 and the unbiased variance) except for eval_out.

Usage: python3 tests/twin/moe_twin.py [OUTDIR]  (default tests/data/twin/moe; needs torch and numpy)
"""
import json
import math
import os
import sys

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

S, CC, W = 16, 20, 9           # state, control features per frame, window frames
E, XC, LAYERS = 16, 16, 2      # encoder width = GRU hidden, X^C width, GRU layers
GI, GH, K = 26, 16, 4          # gating inputs, gating width, experts
HID, OUT = 32, 30              # expert width, output
B = 8                          # batch
STEPS, LR = 10, 1e-3


class ExpertLinear(nn.Module):
    def __init__(self, experts, n_in, n_out):
        super().__init__()
        wb, bb = math.sqrt(6.0 / (n_in * n_out)), math.sqrt(6.0 / n_out)
        self.W = nn.Parameter((torch.rand(experts, n_in, n_out) * 2 - 1) * wb)
        self.b = nn.Parameter((torch.rand(experts, 1, n_out) * 2 - 1) * bb)

    def forward(self, x, a):
        y = torch.zeros(x.shape[0], self.W.shape[2])
        for i in range(self.W.shape[0]):
            y = y + a[:, i:i + 1] * (x @ self.W[i] + self.b[i])
        return y


class LinearWithBatchNorm(nn.Module):
    def __init__(self, n_in, n_out, window, p):
        super().__init__()
        self.linear = nn.Linear(n_in, n_out)
        self.batch_norm = nn.BatchNorm1d(window)
        self.dropout = nn.Dropout(p)

    def forward(self, x):
        return self.dropout(torch.relu(self.batch_norm(self.linear(x))))


class AudioEncoder(nn.Module):
    def __init__(self, p):
        super().__init__()
        self.highway = nn.Sequential(LinearWithBatchNorm(CC, E, W, p), LinearWithBatchNorm(E, E, W, p),
                                     LinearWithBatchNorm(E, E, W, p))
        self.rnn = nn.GRU(E, E, num_layers=LAYERS, batch_first=True, bidirectional=True)
        self.batch_norm = nn.BatchNorm1d(2 * E)
        self.dropout = nn.Dropout(p)
        self.out = nn.Linear(2 * E, XC)

    def forward(self, x):
        x, _ = self.rnn(self.highway(x))
        x = x[:, W // 2, :]
        return self.out(self.dropout(torch.relu(self.batch_norm(x))))


class GatingNetwork(nn.Module):
    def __init__(self, p):
        super().__init__()
        self.model = nn.Sequential(nn.Dropout(p), nn.Linear(GI, GH), nn.ELU(), nn.Dropout(p),
                                   nn.Linear(GH, GH), nn.ELU(), nn.Dropout(p), nn.Linear(GH, K),
                                   nn.Softmax(dim=1))

    def forward(self, x):
        return self.model(x)


class MotionPredictionNetwork(nn.Module):
    def __init__(self, p):
        super().__init__()
        self.dropout = nn.Dropout(p)
        self.E1 = ExpertLinear(K, S + XC, HID)
        self.E2 = ExpertLinear(K, HID, HID)
        self.E3 = ExpertLinear(K, HID, OUT)

    def forward(self, x, a):
        x = F.elu(self.E1(self.dropout(x), a))
        x = F.elu(self.E2(self.dropout(x), a))
        return self.E3(self.dropout(x), a)


class Generator(nn.Module):
    def __init__(self, p_enc=0.0, p=0.0):
        super().__init__()
        self.encoder = AudioEncoder(p_enc)
        self.gating = GatingNetwork(p)
        self.motion = MotionPredictionNetwork(p)

    def forward(self, state, control, phase):
        xc = self.encoder(control)
        alpha = self.gating(phase)
        return self.motion(torch.cat([state, xc], dim=1), alpha), xc, alpha


def c_tensors(m):
    """(name, tensor) in the C model's slab order; the GRU as one flat block."""
    out = []
    for l in range(3):
        h = m.encoder.highway[l]
        pre = "encoder.highway.%d." % l
        out += [(pre + "linear.weight", h.linear.weight), (pre + "linear.bias", h.linear.bias),
                (pre + "batch_norm.weight", h.batch_norm.weight), (pre + "batch_norm.bias", h.batch_norm.bias)]
    out.append(("encoder.rnn", None))
    out += [("encoder.batch_norm.weight", m.encoder.batch_norm.weight),
            ("encoder.batch_norm.bias", m.encoder.batch_norm.bias),
            ("encoder.out.weight", m.encoder.out.weight), ("encoder.out.bias", m.encoder.out.bias)]
    for i in (1, 4, 7):
        out += [("gating.model.%d.weight" % i, m.gating.model[i].weight),
                ("gating.model.%d.bias" % i, m.gating.model[i].bias)]
    for e in ("E1", "E2", "E3"):
        lay = getattr(m.motion, e)
        out += [("motion.%s.W" % e, lay.W), ("motion.%s.b" % e, lay.b)]
    return out


def gru_flat(m, grad):
    rnn = m.encoder.rnn
    parts = []
    for name in rnn._flat_weights_names:
        p = getattr(rnn, name)
        parts.append((p.grad if grad else p).detach().reshape(-1))
    return torch.cat(parts)


def stat_tensors(m):
    out = []
    for l in range(3):
        bn = m.encoder.highway[l].batch_norm
        pre = "encoder.highway.%d.batch_norm." % l
        out += [(pre + "running_mean", bn.running_mean), (pre + "running_var", bn.running_var)]
    bn = m.encoder.batch_norm
    out += [("encoder.batch_norm.running_mean", bn.running_mean),
            ("encoder.batch_norm.running_var", bn.running_var)]
    return out


def save(outdir, name, a):
    a = np.asarray(a)
    if a.ndim > 2:
        a = a.reshape(a.shape[0], -1)
    np.save(os.path.join(outdir, name + ".npy"), np.ascontiguousarray(a))


def save_params(outdir, prefix, m, grad):
    for name, p in c_tensors(m):
        if p is None:
            a = gru_flat(m, grad)
        else:
            a = (p.grad if grad else p).detach()
        save(outdir, prefix + name, a.numpy())


def main():
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join("tests", "data", "twin", "moe")
    os.makedirs(outdir, exist_ok=True)
    torch.manual_seed(20230802)
    torch.set_num_threads(1)
    m = Generator()
    with torch.no_grad():  # batch norms away from 1/0 so their gradients matter
        for bn in [m.encoder.highway[l].batch_norm for l in range(3)] + [m.encoder.batch_norm]:
            bn.weight.add_(0.3 * torch.randn(bn.weight.shape))
            bn.bias.add_(0.3 * torch.randn(bn.bias.shape))
    data = {"state": torch.rand(2 * B, S) * 2 - 1,
            "control": torch.rand(2 * B, W, CC) * 3 - 1,
            "phase": torch.rand(2 * B, GI) * 2 - 1,
            "target": torch.rand(2 * B, OUT) * 2 - 1}
    batch = [{k: v[j * B:(j + 1) * B] for k, v in data.items()} for j in range(2)]

    save_params(outdir, "w_", m, grad=False)
    for k, v in batch[0].items():
        save(outdir, k, v.numpy())
    m.train()
    out, xc, alpha = m(batch[0]["state"], batch[0]["control"], batch[0]["phase"])
    loss = F.mse_loss(out, batch[0]["target"])
    loss.backward()
    save(outdir, "out", out.detach().numpy())
    save(outdir, "xc", xc.detach().numpy())
    save(outdir, "alpha", alpha.detach().numpy())
    save(outdir, "loss", np.array([loss.item()], dtype=np.float64))
    save_params(outdir, "g_", m, grad=True)
    for name, s in stat_tensors(m):
        save(outdir, "s_" + name, s.numpy())

    # Training: 10 Adam steps over the two batches in turn, from the state above.
    opt = torch.optim.Adam(m.parameters(), lr=LR)
    losses = []
    for s in range(STEPS):
        b = batch[s % 2]
        opt.zero_grad(set_to_none=True)
        l = F.mse_loss(m(b["state"], b["control"], b["phase"])[0], b["target"])
        l.backward()
        opt.step()
        losses.append(l.item())
    m.eval()
    with torch.no_grad():
        eval_out = m(batch[0]["state"], batch[0]["control"], batch[0]["phase"])[0]
    for k, v in data.items():
        save(outdir, "data_" + k, v.numpy())
    save(outdir, "train_losses", np.array(losses, dtype=np.float64))
    save(outdir, "eval_out", eval_out.numpy())
    meta = {"state": S, "control": CC, "window": W, "enc_width": E, "xc": XC, "gru_layers": LAYERS,
            "gating_in": GI, "gating_hidden": GH, "experts": K, "hidden": HID, "output": OUT,
            "batch": B, "enc_dropout": 0.0, "dropout": 0.0, "steps": STEPS, "lr": LR,
            "optimiser": "torch.optim.Adam", "torch": torch.__version__}
    with open(os.path.join(outdir, "meta.json"), "w") as f:
        json.dump(meta, f, indent=1)
        f.write("\n")
    print("moe_twin: wrote %s (loss %.6f, last training loss %.6f)" % (outdir, loss.item(), losses[-1]))


if __name__ == "__main__":
    main()
