#!/usr/bin/env python3
"""PyTorch twin of phasegest's periodic autoencoder (SPEC section 7).

Written from the specification, independently of the C code, it builds the
PAE in float32 with torch's own layers (Conv1d, rfft, atan2, autograd) and
exports golden files that tests/test_pae_twin.c compares with the C model:

  weights   w_<name>.npy      the model's parameters, 2-D (first dim, rest)
  inputs    x.npy             [B, C*T] one batch, channel-major per sample
  outputs   out.npy latent.npy signal.npy  [B, ch*T];  amp/freq/offset/phase [B, P]
            loss.npy          [1]  MSE(out, x)
  grads     g_<name>.npy      d loss / d parameter, same shapes as w_<name>
  training  data.npy          [3B, C*T] an epoch of 3 batches, used in order
            train_losses.npy  [10] losses of 10 AdamW steps under the schedule
            train_lrwd.npy    [10, 2] the learning rate and weight decay of each step
            meta.json         sizes and settings

Model: conv1 (C->H, kernel T, padding (T-1)/2) -> LN_v2 (per-row mean and
biased variance over time, eps 1e-5, scale/shift per time step) -> ELU ->
conv2 (H->P) = latent; per channel rFFT power of bins 1..T//2, F = sum f p /
sum p with f_k = k/window, A = 2 sqrt(sum p)/T, B = Re X_0 / T; the phase
uses linear number 1 of P linears for every channel (the reference code's
choice) with S = atan2(v0, v1)/2pi; signal A sin(2pi(F tau + S)) + B with
tau = linspace(-window/2, window/2, T); deconv1 (P->H) -> LN_v2 -> ELU ->
deconv2 (H->C). Optimiser: AI4Animation-style AdamW (p *= 1 - wd, then the
Adam step with lr sqrt(1-b2^t)/(1-b1^t) and eps outside the correction),
parameters without a gradient are skipped. Schedule: cosine with warm
restarts, rewritten every batch, driven the way the reference's trainer
drives it (the epoch start computes batch 0 and may restart the period after
computing it; every later batch uses t = epoch-in-period + j/batches).

Usage: /usr/bin/python3 tests/twin/pae_twin.py [OUTDIR]  (default tests/data/twin/pae)
"""
import json
import math
import os
import sys

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

C, H, P, T = 12, 4, 3, 61     # input curves, hidden, phase channels, frames
WINDOW = 2.0                  # seconds spanned by T frames
B = 8                         # batch
STEPS = 10                    # AdamW steps
BATCHES_PER_EPOCH = 3
PERIOD, MULT = 2, 2           # restart period (epochs) and its factor
LR_MAX, LR_MIN, WD0 = 1e-4, 1e-7, 1e-4


class TimeNorm(nn.Module):
    """LN_v2: normalise each (sample, channel) row over time; scale/shift per step."""

    def __init__(self, steps):
        super().__init__()
        self.alpha = nn.Parameter(torch.ones(steps))
        self.beta = nn.Parameter(torch.zeros(steps))

    def forward(self, x):
        mu = x.mean(dim=2, keepdim=True)
        var = ((x - mu) ** 2).mean(dim=2, keepdim=True)
        return (x - mu) / torch.sqrt(var + 1e-5) * self.alpha + self.beta


class Twin(nn.Module):
    def __init__(self):
        super().__init__()
        pad = (T - 1) // 2
        self.conv1 = nn.Conv1d(C, H, T, padding=pad)
        self.norm1 = TimeNorm(T)
        self.conv2 = nn.Conv1d(H, P, T, padding=pad)
        self.fc = nn.ModuleList([nn.Linear(T, 2) for _ in range(P)])
        self.deconv1 = nn.Conv1d(P, H, T, padding=pad)
        self.denorm1 = TimeNorm(T)
        self.deconv2 = nn.Conv1d(H, C, T, padding=pad)
        bins = torch.arange(1, T // 2 + 1, dtype=torch.float32)
        self.register_buffer("freqs", bins / WINDOW)
        self.register_buffer("tau", torch.linspace(-WINDOW / 2, WINDOW / 2, T))

    def forward(self, x):
        z = self.conv2(F.elu(self.norm1(self.conv1(x))))
        X = torch.fft.rfft(z, dim=2)
        power = X[:, :, 1:].abs() ** 2
        total = power.sum(dim=2)
        freq = (power * self.freqs).sum(dim=2) / total
        amp = 2.0 * torch.sqrt(total) / T
        offset = X.real[:, :, 0] / T
        v = self.fc[1](z)                            # [B, P, 2]: linear 1 for every channel
        phase = torch.atan2(v[..., 0], v[..., 1]) / (2 * math.pi)
        arg = freq[..., None] * self.tau + phase[..., None]
        signal = amp[..., None] * torch.sin(2 * math.pi * arg) + offset[..., None]
        out = self.deconv2(F.elu(self.denorm1(self.deconv1(signal))))
        return out, z, signal, amp, freq, offset, phase


# Parameter names and order of the C model; fc is the one linear in use.
def named_params(m):
    return [("conv1.weight", m.conv1.weight), ("conv1.bias", m.conv1.bias),
            ("norm1.alpha", m.norm1.alpha), ("norm1.beta", m.norm1.beta),
            ("conv2.weight", m.conv2.weight), ("conv2.bias", m.conv2.bias),
            ("fc.weight", m.fc[1].weight), ("fc.bias", m.fc[1].bias),
            ("deconv1.weight", m.deconv1.weight), ("deconv1.bias", m.deconv1.bias),
            ("denorm1.alpha", m.denorm1.alpha), ("denorm1.beta", m.denorm1.beta),
            ("deconv2.weight", m.deconv2.weight), ("deconv2.bias", m.deconv2.bias)]


class AdamW:
    """p <- p (1 - wd); p <- p - lr sqrt(1 - b2^t)/(1 - b1^t) m / (sqrt(v) + eps)."""

    def __init__(self, params, b1=0.9, b2=0.999, eps=1e-8):
        self.params, self.b1, self.b2, self.eps = list(params), b1, b2, eps
        self.state = {}

    @torch.no_grad()
    def step(self, lr, wd):
        for p in self.params:
            if p.grad is None:
                continue
            st = self.state.setdefault(id(p), [0, torch.zeros_like(p), torch.zeros_like(p)])
            st[0] += 1
            t, m, v = st
            m.mul_(self.b1).add_(p.grad, alpha=1 - self.b1)
            v.mul_(self.b2).addcmul_(p.grad, p.grad, value=1 - self.b2)
            size = lr * math.sqrt(1 - self.b2 ** t) / (1 - self.b1 ** t)
            p.mul_(1 - wd).addcdiv_(m, v.sqrt().add_(self.eps), value=-size)


class Schedule:
    """Cosine warm restarts, stepped like the reference trainer steps it."""

    def __init__(self, batch, samples):
        self.batch, self.samples = batch, samples
        self.period, self.epoch_in_period = PERIOD, -1
        batches = -(-samples // batch)
        self.fraction = torch.linspace(0, 1, batches + 1).tolist()

    def values(self, t):
        eta = 0.5 * (1 + math.cos(math.pi * t / self.period))
        lr = LR_MIN + (LR_MAX - LR_MIN) * eta
        wd = WD0 * eta * math.sqrt(self.batch / (self.samples * self.period))
        return lr, wd

    def start_epoch(self):
        """Values for batch 0; a finished period restarts after computing them."""
        self.epoch_in_period += 1
        out = self.values(self.epoch_in_period + self.fraction[0])
        if self.epoch_in_period >= self.period:
            self.period = math.ceil(self.period * MULT)
            self.epoch_in_period = 0
        return out

    def batch_values(self, j):
        return self.values(self.epoch_in_period + self.fraction[j])


def save(outdir, name, a):
    a = np.asarray(a)
    if a.ndim > 2:
        a = a.reshape(a.shape[0], -1)
    np.save(os.path.join(outdir, name + ".npy"), np.ascontiguousarray(a))


def main():
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join("tests", "data", "twin", "pae")
    os.makedirs(outdir, exist_ok=True)
    torch.manual_seed(20230801)
    torch.set_num_threads(1)
    m = Twin()
    with torch.no_grad():  # norms away from 1/0 so their gradients matter
        for norm in (m.norm1, m.denorm1):
            norm.alpha.add_(0.2 * torch.randn(T))
            norm.beta.add_(0.2 * torch.randn(T))
    data = 0.5 * torch.randn(BATCHES_PER_EPOCH * B, C, T)
    x = data[:B].clone()

    for name, p in named_params(m):
        save(outdir, "w_" + name, p.detach().numpy())
    save(outdir, "x", x.numpy())
    out, z, signal, amp, freq, offset, phase = m(x)
    loss = F.mse_loss(out, x)
    loss.backward()
    for name, a in (("out", out), ("latent", z), ("signal", signal), ("amp", amp),
                    ("freq", freq), ("offset", offset), ("phase", phase)):
        save(outdir, name, a.detach().numpy())
    save(outdir, "loss", np.array([loss.item()], dtype=np.float64))
    for name, p in named_params(m):
        save(outdir, "g_" + name, p.grad.numpy())

    # Training: 10 steps over epochs of 3 batches, in order, from the same weights.
    m.zero_grad(set_to_none=True)
    opt = AdamW(m.parameters())
    sched = Schedule(B, BATCHES_PER_EPOCH * B)
    losses, lrwd = [], []
    for s in range(STEPS):
        j = s % BATCHES_PER_EPOCH
        lr, wd = sched.start_epoch() if j == 0 else sched.batch_values(j)
        xb = data[j * B:(j + 1) * B]
        m.zero_grad(set_to_none=True)
        l = F.mse_loss(m(xb)[0], xb)
        l.backward()
        opt.step(lr, wd)
        losses.append(l.item())
        lrwd.append([lr, wd])
    save(outdir, "data", data.numpy())
    save(outdir, "train_losses", np.array(losses, dtype=np.float64))
    save(outdir, "train_lrwd", np.array(lrwd, dtype=np.float64))
    meta = {"in_channels": C, "hidden_channels": H, "phase_channels": P, "frames": T,
            "kernel": T, "window": WINDOW, "batch": B, "steps": STEPS,
            "batches_per_epoch": BATCHES_PER_EPOCH, "restart_period": PERIOD,
            "restart_mult": MULT, "lr_max": LR_MAX, "lr_min": LR_MIN, "wd": WD0,
            "phase_mode": "shared (linear 1, atan2(v0, v1))", "torch": torch.__version__}
    with open(os.path.join(outdir, "meta.json"), "w") as f:
        json.dump(meta, f, indent=1)
        f.write("\n")
    print("pae_twin: wrote %s (loss %.6f, last training loss %.6f)" % (outdir, loss.item(), losses[-1]))


if __name__ == "__main__":
    main()
