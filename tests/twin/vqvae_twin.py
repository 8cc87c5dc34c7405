#!/usr/bin/env python3
"""PyTorch twin of phasegest's VQ-VAE (SPEC section 7).

Written from the specification and the reference's layer list, independently
of the C code: torch's own Conv1d, ConvTranspose1d, Linear, autograd and
torch.optim.Adam, in float64 as the reference trains (the C model is float32;
tests/test_vqvae_grad.c covers the float32 side against a double reference).
It exports golden files that tests/test_vqvae_twin.c compares with the C model:

  weights   w_<name>.npy      initial parameters, 2-D (first dim, rest)
  inputs    x.npy             [B, C*T] one batch, channel-major per sample
  forward   z.npy zq.npy [B, D]; idx.npy [B]; out.npy [B, C*T];
            loss.npy          [3] recon, qloss, loss of a training forward
  grads     g_<name>.npy      d loss / d parameter (straight-through estimator)
  EMA       ema_size.npy [N], ema_w.npy [N, D], codebook_ema.npy [N, D]: the
            statistics and codebook after that forward's EMA update
  training  data.npy          [BATCHES*B, C*T] an epoch of batches, in order
            fresh.npy         [EPOCHS, N*D] the uniform draws of each epoch's
                              re-initialisation of unused codes
            train_losses.npy  [STEPS] loss of each Adam step
            train_used.npy    [EPOCHS] codes used in each epoch
            train_reset.npy   [EPOCHS] codes re-initialised after each epoch
            final_<name>.npy  parameters after the last step
            final_ema_size.npy, final_ema_w.npy
            meta.json         sizes and settings

Model: 4 x (Conv1d k3 p1, ReLU) C->H->H->H->H, flatten channel-major, Linear
-> z (D); nearest codebook row by L2 (first index on ties); z_st = z +
(z_q - z).detach(); decoder Linear(D -> H*T), view [H, T], ConvTranspose1d
conv4, conv3, conv2 (H->H) each with a ReLU, conv1 (H->C) without.
loss = mse(out, x) + mean((z_q.detach() - z)^2) + 0.25 mean((z_q - z.detach())^2).
The codebook is a parameter (Adam steps it like the rest). After each
training forward: EMA of the cluster sizes (decay 0.99) with additive
smoothing 1e-9 and of the per-code sums; codebook = sums / sizes; the sums
start as the initial codebook, the sizes at 0. After each epoch the codes no
sample chose are re-initialised to a uniform draw in [-1/N, 1/N) and, with
phasegest's default (a documented deviation from the reference), their EMA
statistics too: sum = draw * RESET_COUNT, size = RESET_COUNT.

Usage: /usr/bin/python3 tests/twin/vqvae_twin.py [OUTDIR]  (default tests/data/twin/vqvae)
(VQ_TWIN_SEED=N picks another torch seed; the committed fixtures use the default.)
"""
import json
import os
import sys

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

C, T, H, K, D, N = 5, 6, 8, 3, 4, 16   # channels, frames, hidden, kernel, code size, codes
B = 12                                  # batch
BATCHES = 3                             # batches per epoch
STEPS = 10                              # Adam steps (epochs end after steps 3, 6, 9)
LR = 1e-3
BETA, DECAY, EPS = 0.25, 0.99, 1e-9
RESET_COUNT = 1.0
ENC_GAIN = 30.0               # encoder fc weights scaled from PyTorch's init
INIT_RANGE = 1.0 / 2048       # initial codes: the reference's scale, not 1/N


class Twin(nn.Module):
    def __init__(self):
        super().__init__()
        pad = (K - 1) // 2
        self.enc = nn.ModuleList([nn.Conv1d(C if i == 0 else H, H, K, padding=pad) for i in range(4)])
        self.enc_fc = nn.Linear(H * T, D)
        self.dec_fc = nn.Linear(D, H * T)
        # in order of use: the reference's conv4, conv3, conv2 (H->H), conv1 (H->C)
        self.dec = nn.ModuleList([nn.ConvTranspose1d(H, C if i == 3 else H, K, padding=pad)
                                  for i in range(4)])
        self.codebook = nn.Parameter(torch.empty(N, D).uniform_(-1.0 / N, 1.0 / N))
        self.register_buffer("ema_size", torch.zeros(N))
        self.register_buffer("ema_w", self.codebook.detach().clone())
        self.counts = torch.zeros(N, dtype=torch.int64)

    def encode(self, x):
        h = x
        for conv in self.enc:
            h = F.relu(conv(h))
        return self.enc_fc(h.reshape(h.shape[0], -1))

    def nearest(self, z):
        d = (z ** 2).sum(1, keepdim=True) + (self.codebook ** 2).sum(1) - 2 * z @ self.codebook.t()
        top = torch.topk(d, 2, dim=1, largest=False).values
        self.margin = float(((top[:, 1] - top[:, 0]) / (1 + top[:, 0])).min())
        return torch.argmin(d, dim=1)

    def forward(self, x, train):
        z = self.encode(x)
        idx = self.nearest(z.detach())
        onehot = F.one_hot(idx, N).to(z.dtype)
        zq = onehot @ self.codebook
        qloss = ((zq.detach() - z) ** 2).mean() + BETA * ((zq - z.detach()) ** 2).mean()
        zst = z + (zq - z).detach()
        h = self.dec_fc(zst).reshape(x.shape[0], H, T)
        for i, conv in enumerate(self.dec):
            h = conv(h)
            if i < 3:
                h = F.relu(h)
        recon = F.mse_loss(h, x)
        if train:
            self.counts += onehot.sum(0).to(torch.int64)
            self.ema(onehot, z.detach())
        return h, z, zq, idx, recon, qloss

    @torch.no_grad()
    def ema(self, onehot, z):
        size = DECAY * self.ema_size + (1 - DECAY) * onehot.sum(0)
        n = size.sum()
        self.ema_size = (size + EPS) / (n + N * EPS) * n
        self.ema_w = DECAY * self.ema_w + (1 - DECAY) * onehot.t() @ z
        self.codebook.data.copy_(self.ema_w / self.ema_size[:, None])

    @torch.no_grad()
    def reset_unused(self, fresh):
        unused = self.counts == 0
        self.codebook.data[unused] = fresh[unused]
        self.ema_w[unused] = fresh[unused] * RESET_COUNT
        self.ema_size[unused] = RESET_COUNT
        n = int(unused.sum())
        self.counts.zero_()
        return n


def named_params(m):
    out = []
    for i in range(4):
        out += [("encoder.conv%d.weight" % (i + 1), m.enc[i].weight),
                ("encoder.conv%d.bias" % (i + 1), m.enc[i].bias)]
    out += [("encoder.fc.weight", m.enc_fc.weight), ("encoder.fc.bias", m.enc_fc.bias),
            ("decoder.fc.weight", m.dec_fc.weight), ("decoder.fc.bias", m.dec_fc.bias)]
    for i in range(4):
        out += [("decoder.conv%d.weight" % (4 - i), m.dec[i].weight),
                ("decoder.conv%d.bias" % (4 - i), m.dec[i].bias)]
    out.append(("vq.embedding.weight", m.codebook))
    return out


def save(outdir, name, a):
    a = np.asarray(a, dtype=np.float64)
    if a.ndim > 2:
        a = a.reshape(a.shape[0], -1)
    np.save(os.path.join(outdir, name + ".npy"), np.ascontiguousarray(a))


def smooth_data(g, rows):
    """Smooth random curves, like rotation vectors of a moving joint."""
    t = torch.linspace(0, 1, T, dtype=torch.float64)
    f = 0.5 + 2.0 * torch.rand(rows, C, 1, generator=g, dtype=torch.float64)
    ph = 6.28 * torch.rand(rows, C, 1, generator=g, dtype=torch.float64)
    a = 0.2 + 0.6 * torch.rand(rows, C, 1, generator=g, dtype=torch.float64)
    off = 4.0 * torch.rand(rows, C, 1, generator=g, dtype=torch.float64) - 2.0  # poses apart
    return (a * torch.sin(6.28 * f * t + ph) + off
            + 0.05 * torch.randn(rows, C, T, generator=g, dtype=torch.float64))


def main():
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join("tests", "data", "twin", "vqvae")
    os.makedirs(outdir, exist_ok=True)
    torch.manual_seed(int(os.environ.get("VQ_TWIN_SEED", "20230803")))
    torch.set_num_threads(1)
    m = Twin().double()          # as the reference: float32 init, then float64
    m.ema_w = m.codebook.detach().clone()
    m.ema_size = torch.zeros(N, dtype=torch.float64)
    with torch.no_grad():        # an encoder whose codes spread like a trained one's
        m.enc_fc.weight.mul_(ENC_GAIN)
        m.enc_fc.weight.copy_(m.enc_fc.weight.float().double())
    with torch.no_grad():        # the scale of the reference's initial codes (1/2048)
        m.codebook.uniform_(-INIT_RANGE, INIT_RANGE)
        m.codebook.copy_(m.codebook.float().double())  # float32 values: the same on both sides
        m.ema_w = m.codebook.detach().clone()
    g = torch.Generator().manual_seed(7)
    data = smooth_data(g, BATCHES * B).float().double()
    x = data[:B].clone()
    init = [(name, p.detach().clone()) for name, p in named_params(m)]
    init_ema = (m.ema_size.clone(), m.ema_w.clone())
    for name, p in init:
        save(outdir, "w_" + name, p.numpy())
    save(outdir, "x", x.reshape(B, -1).numpy())

    out, z, zq, idx, recon, qloss = m(x, train=True)
    loss = recon + qloss
    loss.backward()
    margins = [m.margin]
    first_codes = sorted(set(idx.tolist()))
    save(outdir, "z", z.detach().numpy())
    save(outdir, "zq", zq.detach().numpy())
    save(outdir, "idx", idx.numpy().astype(np.float64))
    save(outdir, "out", out.detach().reshape(B, -1).numpy())
    save(outdir, "loss", np.array([recon.item(), qloss.item(), loss.item()]))
    for name, p in named_params(m):
        save(outdir, "g_" + name, p.grad.numpy())
    save(outdir, "ema_size", m.ema_size.numpy())
    save(outdir, "ema_w", m.ema_w.numpy())
    save(outdir, "codebook_ema", m.codebook.detach().numpy())

    # Training from the same initial state: epochs of BATCHES batches in order,
    # unused codes re-initialised after each epoch.
    with torch.no_grad():
        for (name, p), (_, p0) in zip(named_params(m), init):
            p.copy_(p0)
    m.ema_size, m.ema_w = init_ema[0].clone(), init_ema[1].clone()
    m.counts.zero_()
    m.zero_grad(set_to_none=True)
    opt = torch.optim.Adam(m.parameters(), lr=LR)
    epochs = (STEPS + BATCHES - 1) // BATCHES
    fresh_all = (2.0 / N) * torch.rand(epochs, N, D, generator=g, dtype=torch.float64) - 1.0 / N
    fresh_all = fresh_all.float().double()
    losses, used, reset = [], [], []
    for s in range(STEPS):
        j = s % BATCHES
        xb = data[j * B:(j + 1) * B]
        opt.zero_grad(set_to_none=True)
        o, _, _, _, rl, ql = m(xb, train=True)
        margins.append(m.margin)
        (rl + ql).backward()
        opt.step()
        losses.append((rl + ql).item())
        if j == BATCHES - 1:
            used.append(int((m.counts > 0).sum()))
            reset.append(m.reset_unused(fresh_all[len(used) - 1]))
    save(outdir, "data", data.reshape(BATCHES * B, -1).numpy())
    save(outdir, "fresh", fresh_all.reshape(epochs, -1).numpy())
    save(outdir, "train_losses", np.array(losses))
    save(outdir, "train_used", np.array(used, dtype=np.float64))
    save(outdir, "train_reset", np.array(reset, dtype=np.float64))
    for name, p in named_params(m):
        save(outdir, "final_" + name, p.detach().numpy())
    save(outdir, "final_ema_size", m.ema_size.numpy())
    save(outdir, "final_ema_w", m.ema_w.numpy())
    meta = {"in_channels": C, "frames": T, "hidden": H, "kernel": K, "dim": D, "codes": N,
            "batch": B, "batches_per_epoch": BATCHES, "steps": STEPS, "lr": LR, "beta": BETA,
            "decay": DECAY, "epsilon": EPS, "reset": "stats", "reset_count": RESET_COUNT,
            "codebook_adam": True, "dtype": "float64", "min_margin": min(margins),
            "encoder_fc_gain": ENC_GAIN, "init_range": INIT_RANGE,
            "torch": torch.__version__}
    with open(os.path.join(outdir, "meta.json"), "w") as f:
        json.dump(meta, f, indent=1)
        f.write("\n")
    print("vqvae_twin: wrote %s (loss %.6f, last training loss %.6f, codes used per epoch %s, "
          "reset %s, smallest relative distance margin %.2e, first batch's codes %s)"
          % (outdir, loss.item(), losses[-1], used, reset, min(margins), first_codes))


if __name__ == "__main__":
    main()
