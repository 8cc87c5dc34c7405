#!/usr/bin/env python3
"""PyTorch training step of the periodic autoencoder at the reference size, for
comparison with bench_pae (same model, same batch, same machine).

The model is the reference's (FineMotion src/pae/model.py, SPEC section 7):
conv1 (78->26, kernel 61, padding 30) -> LN_v2 -> ELU -> conv2 (26->8) ->
rFFT frequency/amplitude/offset, phase from fc[1] for every channel ->
A sin(2pi(F t + S)) + B -> deconv1 (8->26) -> LN_v2 -> ELU -> deconv2 (26->78),
MSE loss, AdamW. Input [B, C, T] (channel-major, as pg_pae takes it).

Prints one line per thread count: ms/step (forward, backward, optimiser),
samples/s, and the GFLOP/s of the nominal convolution count bench_pae uses.
Usage: python3 bench/pae_torch.py [STEPS]
"""
import math
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F

C, H, P, T, B = 78, 26, 8, 61, 512
WINDOW = 2.0


class TimeNorm(nn.Module):
    def __init__(self, steps):
        super().__init__()
        self.alpha = nn.Parameter(torch.ones(steps))
        self.beta = nn.Parameter(torch.zeros(steps))

    def forward(self, x):
        mu = x.mean(dim=2, keepdim=True)
        var = ((x - mu) ** 2).mean(dim=2, keepdim=True)
        return (x - mu) / torch.sqrt(var + 1e-5) * self.alpha + self.beta


class PAE(nn.Module):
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
        self.register_buffer("freqs", torch.arange(1, T // 2 + 1, dtype=torch.float32) / WINDOW)
        self.register_buffer("tau", torch.linspace(-WINDOW / 2, WINDOW / 2, T))

    def forward(self, x):
        y = self.conv2(F.elu(self.norm1(self.conv1(x))))
        spec = torch.fft.rfft(y, dim=2)
        power = spec.abs()[:, :, 1:] ** 2
        freq = (self.freqs * power).sum(2) / power.sum(2)
        amp = 2 * torch.sqrt(power.sum(2)) / T
        off = spec.real[:, :, 0] / T
        v = self.fc[1](y)  # the reference evaluates fc[1] for every channel
        phase = torch.atan2(v[:, :, 0], v[:, :, 1]) / (2 * math.pi)
        sig = amp.unsqueeze(2) * torch.sin(2 * math.pi * (freq.unsqueeze(2) * self.tau + phase.unsqueeze(2))) \
            + off.unsqueeze(2)
        return self.deconv2(F.elu(self.denorm1(self.deconv1(sig))))


def conv_flops(batch):
    per = 2.0 * batch * T * T
    fwd = per * (C * H + H * P + P * H + H * C)
    return fwd, fwd + fwd + per * (H * P + P * H + H * C)


def bench(threads, steps):
    torch.set_num_threads(threads)
    torch.manual_seed(1)
    m = PAE()
    opt = torch.optim.AdamW(m.parameters(), lr=1e-4, weight_decay=1e-4)
    x = torch.rand(B, C, T) * 2 - 1
    tf = tb = to = c0 = 0.0
    for s in range(-1, steps):  # step -1 warms up
        if s == 0:
            c0 = time.process_time()
        t0 = time.perf_counter()
        loss = F.mse_loss(m(x), x)
        t1 = time.perf_counter()
        opt.zero_grad()
        loss.backward()
        t2 = time.perf_counter()
        opt.step()
        t3 = time.perf_counter()
        if s >= 0:
            tf, tb, to = tf + t1 - t0, tb + t2 - t1, to + t3 - t2
    step = (tf + tb + to) / steps
    cpu = (time.process_time() - c0) / steps  # all threads' CPU time
    _, train_flops = conv_flops(B)
    print(f"PyTorch {torch.__version__} PAE train  {threads} thread{'s' if threads > 1 else ' '}  batch {B}: "
          f"{1e3 * step:7.1f} ms/step (forward {1e3 * tf / steps:.1f}, backward {1e3 * tb / steps:.1f}, "
          f"AdamW {1e3 * to / steps:.2f})  {B / step:7.0f} samples/s  {train_flops / step / 1e9:6.1f} GFLOP/s  "
          f"CPU {1e3 * cpu:.1f} ms/step  (loss {loss.item():.4f})")
    with torch.no_grad():
        t0 = time.perf_counter()
        for _ in range(steps):
            m(x)
        tinf = (time.perf_counter() - t0) / steps
    fwd_flops, _ = conv_flops(B)
    print(f"PyTorch {torch.__version__} PAE infer  {threads} thread{'s' if threads > 1 else ' '}  batch {B}: "
          f"{1e3 * tinf:7.1f} ms/batch  {B / tinf:7.0f} samples/s  {fwd_flops / tinf / 1e9:6.1f} GFLOP/s")


if __name__ == "__main__":
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    for th in (1, 2):
        bench(th, steps)
