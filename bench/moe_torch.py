#!/usr/bin/env python3
"""PyTorch training step of the motion generator at the reference size, for
comparison with bench_moe (same model, same batch, same machine).

The model is the reference's (FineMotion src/mann/model.py, SPEC section 7):
state 228, control 332 x 61 frames: 3 x (Linear -> BatchNorm1d over the 61
window positions -> ReLU -> Dropout 0.1), GRU (2 layers, bidirectional,
hidden 228) read at the centre step -> BatchNorm1d(456) -> ReLU -> Dropout ->
Linear(456 -> 228) = X^C; gating Dropout 0.3 -> Linear(208, 64) -> ELU ->
Linear(64, 64) -> ELU -> Linear(64, 8) -> softmax; experts E1 (456 -> 1024),
E2 (1024 -> 1024), E3 (1024 -> 452), 8 each, blended by the gating weights;
MSE loss, Adam. The expert layers use one batched product for all experts
(x . W[K][in][out] by einsum, then the blend), the fast form in PyTorch.

Prints one line per thread count: seconds per step (forward, backward, Adam)
and samples/s. Usage: python3 bench/moe_torch.py [STEPS] [BATCH]
"""
import math
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F

S, CC, W = 228, 332, 61
E, XC = S, S
GI, GH, K = 13 * 16, 64, 8
HID, OUT = 1024, S + 7 * 32


class ExpertLinear(nn.Module):
    def __init__(self, n_in, n_out):
        super().__init__()
        wb, bb = math.sqrt(6.0 / (n_in * n_out)), math.sqrt(6.0 / n_out)
        self.W = nn.Parameter((torch.rand(K, n_in, n_out) * 2 - 1) * wb)
        self.b = nn.Parameter((torch.rand(K, 1, n_out) * 2 - 1) * bb)

    def forward(self, x, a):
        y = torch.einsum("bi,kio->bko", x, self.W) + self.b.transpose(0, 1)
        return torch.einsum("bk,bko->bo", a, y)


class LinearWithBatchNorm(nn.Module):
    def __init__(self, n_in, n_out):
        super().__init__()
        self.linear = nn.Linear(n_in, n_out)
        self.batch_norm = nn.BatchNorm1d(W)
        self.dropout = nn.Dropout(0.1)

    def forward(self, x):
        return self.dropout(torch.relu(self.batch_norm(self.linear(x))))


class Generator(nn.Module):
    def __init__(self):
        super().__init__()
        self.highway = nn.Sequential(LinearWithBatchNorm(CC, E), LinearWithBatchNorm(E, E),
                                     LinearWithBatchNorm(E, E))
        self.rnn = nn.GRU(E, E, num_layers=2, batch_first=True, bidirectional=True)
        self.bn = nn.BatchNorm1d(2 * E)
        self.out = nn.Linear(2 * E, XC)
        self.gating = nn.Sequential(nn.Dropout(0.3), nn.Linear(GI, GH), nn.ELU(), nn.Dropout(0.3),
                                    nn.Linear(GH, GH), nn.ELU(), nn.Dropout(0.3), nn.Linear(GH, K),
                                    nn.Softmax(dim=1))
        self.E1, self.E2, self.E3 = ExpertLinear(S + XC, HID), ExpertLinear(HID, HID), ExpertLinear(HID, OUT)
        self.drop = nn.Dropout(0.3)

    def forward(self, state, control, phase):
        x, _ = self.rnn(self.highway(control))
        xc = self.out(F.dropout(torch.relu(self.bn(x[:, W // 2, :])), 0.1, self.training))
        a = self.gating(phase)
        h = torch.cat([state, xc], dim=1)
        h = F.elu(self.E1(self.drop(h), a))
        h = F.elu(self.E2(self.drop(h), a))
        return self.E3(self.drop(h), a)


def main():
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    B = int(sys.argv[2]) if len(sys.argv) > 2 else 2048
    torch.manual_seed(1)
    m = Generator()
    opt = torch.optim.Adam(m.parameters(), lr=1e-4)
    state, control = torch.randn(B, S), torch.randn(B, W, CC)
    phase, target = torch.randn(B, GI), torch.randn(B, OUT)
    print(f"moe_torch: PyTorch {torch.__version__}, motion generator "
          f"{sum(p.numel() for p in m.parameters())} parameters, batch {B}")
    for threads in (1, 2):
        torch.set_num_threads(threads)
        tf = tb = to = 0.0
        for i in range(steps + 1):  # the first step warms up
            t0 = time.perf_counter()
            loss = F.mse_loss(m(state, control, phase), target)
            t1 = time.perf_counter()
            opt.zero_grad()
            loss.backward()
            t2 = time.perf_counter()
            opt.step()
            t3 = time.perf_counter()
            if i > 0:
                tf, tb, to = tf + t1 - t0, tb + t2 - t1, to + t3 - t2
        n = steps
        print(f"training, batch {B}, {threads} thread{'s' if threads > 1 else ''}: forward "
              f"{tf / n:.2f} s, backward {tb / n:.2f} s, Adam {to / n:.3f} s -> "
              f"{B * n / (tf + tb + to):.0f} samples/s, loss {loss.item():.4f}")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
