#!/usr/bin/python3
"""Writes the PyTorch golden files of the NN engine: tests/data/golden/nn_{lstm,mlp}.json.

Run by hand (never in CI) with Debian's PyTorch:  apt-get install -y python3-torch
    /usr/bin/python3 tests/golden/make_torch_golden.py
and commit the JSON files. tests/nn/test_nn_golden.cpp compares pamctl's engine to them
without needing torch.

Each file holds, for one small network of the paper's architecture:
  spec        sizes (pamctl::nn::NetworkSpec fields)
  tensors     weights and BN buffers under pamctl's names (float32-representable values)
  windows     [N, T, D] inputs, targets [N, O]
  eval_out    outputs in eval mode (BN running statistics)
  train_loss  MSE with BN in training mode (batch statistics)
  gradients   d train_loss / d parameter, pamctl's names
  gradients_float32  the same gradients computed by PyTorch in float32 (same inputs)
  adam        after 1 and 3 Adam steps on that batch (lr, betas, eps given): all tensors,
              including the BN running statistics updated by each training-mode forward pass.
All arithmetic is float64 (but gradients_float32) so that the files are an exact reference.

pamctl fuses the two LSTM biases into one. Adam on (bias_ih, bias_hh) is not Adam on their
sum (both get the same step), so the reference model keeps bias_hh at zero, frozen, and holds
the fused bias in bias_ih; the forward pass is unchanged.
"""
import copy
import json
import os

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "data", "golden")
LR, BETAS, EPS = 1e-2, (0.9, 0.999), 1e-8


class Paper(torch.nn.Module):
    """Body (stacked LSTM returning sequences, or dense tanh layers) -> last step -> BN ->
    PReLU -> Linear."""

    def __init__(self, arch, inputs, hidden, outputs):
        super().__init__()
        self.arch = arch
        if arch == "lstm":
            assert len(set(hidden)) == 1
            self.lstm = torch.nn.LSTM(inputs, hidden[0], num_layers=len(hidden), batch_first=True)
        else:
            layers, d = [], inputs
            for h in hidden:
                layers += [torch.nn.Linear(d, h), torch.nn.Tanh()]
                d = h
            self.dense = torch.nn.Sequential(*layers)
        self.bn = torch.nn.BatchNorm1d(hidden[-1])
        self.prelu = torch.nn.PReLU(hidden[-1])
        self.out = torch.nn.Linear(hidden[-1], outputs)

    def forward(self, x):  # x: [N, T, D]
        if self.arch == "lstm":
            y, _ = self.lstm(x)
            last = y[:, -1, :]
        else:
            last = self.dense(x[:, -1, :])
        return self.out(self.prelu(self.bn(last)))


def f32(t):
    return t.detach().float().double()


def prepare(model, gen):
    """float32-representable values, fused LSTM biases, non-trivial BN and PReLU."""
    with torch.no_grad():
        if model.arch == "lstm":
            for k in range(model.lstm.num_layers):
                bi = getattr(model.lstm, f"bias_ih_l{k}")
                bh = getattr(model.lstm, f"bias_hh_l{k}")
                bi.copy_(bi + bh)
                bh.zero_()
                bh.requires_grad_(False)
            # Livelier gates than the default init so that saturation paths are exercised.
            for name, p in model.lstm.named_parameters():
                if name.startswith("weight"):
                    p.mul_(2.0)
        h = model.bn.num_features
        model.bn.weight.copy_(1.0 + 0.5 * (torch.rand(h, generator=gen, dtype=torch.float64) - 0.5))
        model.bn.bias.copy_(0.5 * (torch.rand(h, generator=gen, dtype=torch.float64) - 0.5))
        model.bn.running_mean.copy_(0.2 * torch.randn(h, generator=gen, dtype=torch.float64))
        model.bn.running_var.copy_(0.05 + torch.rand(h, generator=gen, dtype=torch.float64))
        model.prelu.weight.copy_(torch.rand(h, generator=gen, dtype=torch.float64) - 0.5)
        for t in list(model.parameters()) + list(model.buffers()):
            if t.dtype == torch.float64:
                t.copy_(f32(t))


def pamctl_tensors(model):
    """state_dict -> pamctl names and shapes (row-major flat values)."""
    out = []

    def add(name, t):
        out.append({"name": name, "shape": list(t.shape), "values": t.detach().reshape(-1).tolist()})

    if model.arch == "lstm":
        for k in range(model.lstm.num_layers):
            add(f"lstm.{k}.weight_ih", getattr(model.lstm, f"weight_ih_l{k}"))
            add(f"lstm.{k}.weight_hh", getattr(model.lstm, f"weight_hh_l{k}"))
            add(f"lstm.{k}.bias", getattr(model.lstm, f"bias_ih_l{k}") +
                getattr(model.lstm, f"bias_hh_l{k}"))
    else:
        linears = [m for m in model.dense if isinstance(m, torch.nn.Linear)]
        for k, lin in enumerate(linears):
            add(f"dense.{k}.weight", lin.weight)
            add(f"dense.{k}.bias", lin.bias)
    add("bn.weight", model.bn.weight)
    add("bn.bias", model.bn.bias)
    add("bn.running_mean", model.bn.running_mean)
    add("bn.running_var", model.bn.running_var)
    add("prelu.alpha", model.prelu.weight)
    add("out.weight", model.out.weight)
    add("out.bias", model.out.bias)
    return out


def pamctl_gradients(model):
    g = {}
    if model.arch == "lstm":
        for k in range(model.lstm.num_layers):
            g[f"lstm.{k}.weight_ih"] = getattr(model.lstm, f"weight_ih_l{k}").grad
            g[f"lstm.{k}.weight_hh"] = getattr(model.lstm, f"weight_hh_l{k}").grad
            g[f"lstm.{k}.bias"] = getattr(model.lstm, f"bias_ih_l{k}").grad
    else:
        linears = [m for m in model.dense if isinstance(m, torch.nn.Linear)]
        for k, lin in enumerate(linears):
            g[f"dense.{k}.weight"] = lin.weight.grad
            g[f"dense.{k}.bias"] = lin.bias.grad
    g["bn.weight"] = model.bn.weight.grad
    g["bn.bias"] = model.bn.bias.grad
    g["prelu.alpha"] = model.prelu.weight.grad
    g["out.weight"] = model.out.weight.grad
    g["out.bias"] = model.out.bias.grad
    return [{"name": n, "shape": list(t.shape), "values": t.reshape(-1).tolist()}
            for n, t in g.items()]


def make(arch, inputs, hidden, outputs, lookback, count, seed):
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed + 1)
    model = Paper(arch, inputs, hidden, outputs).double()
    prepare(model, gen)
    x = f32(torch.randn(count, lookback, inputs, generator=gen, dtype=torch.float64))
    y = f32(torch.randn(count, outputs, generator=gen, dtype=torch.float64))
    doc = {
        "generator": "tests/golden/make_torch_golden.py",
        "torch_version": torch.__version__,
        "spec": {"arch": arch, "inputs": inputs, "outputs": outputs, "hidden": hidden,
                 "lookback": lookback, "batchnorm": True, "prelu": True},
        "tensors": pamctl_tensors(model),
        "windows": x.reshape(-1).tolist(),
        "targets": y.reshape(-1).tolist(),
        "count": count,
    }
    saved = copy.deepcopy(model.state_dict())
    model.eval()
    with torch.no_grad():
        doc["eval_out"] = model(x).reshape(-1).tolist()
    model.train()
    loss = torch.nn.functional.mse_loss(model(x), y)
    model.zero_grad()
    loss.backward()
    doc["train_loss"] = loss.item()
    doc["gradients"] = pamctl_gradients(model)
    # The same step in float32 PyTorch from the same (float32-representable) values: how far
    # float32 arithmetic itself lands from the float64 gradients on this case, the yardstick of
    # pamctl's float32 path (tests/nn/test_nn_golden.cpp).
    m32 = copy.deepcopy(model).float()
    m32.load_state_dict({k: v.float() for k, v in saved.items()})
    m32.train()
    m32.zero_grad()
    torch.nn.functional.mse_loss(m32(x.float()), y.float()).backward()
    doc["gradients_float32"] = pamctl_gradients(m32)
    # Restart from the same weights and buffers (the forward above updated the running stats).
    model.load_state_dict(saved)
    opt = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=LR,
                           betas=BETAS, eps=EPS)
    doc["adam"] = {"lr": LR, "beta1": BETAS[0], "beta2": BETAS[1], "eps": EPS, "after": []}
    for step in range(1, 4):
        opt.zero_grad()
        torch.nn.functional.mse_loss(model(x), y).backward()
        opt.step()
        if step in (1, 3):
            doc["adam"]["after"].append({"steps": step, "tensors": pamctl_tensors(model)})
    return doc


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, args in {"nn_lstm.json": ("lstm", 2, [8, 8], 2, 5, 6, 11),
                       "nn_mlp.json": ("mlp", 2, [8, 8], 1, 1, 7, 12)}.items():
        arch, inputs, hidden, outputs, lookback, count, seed = args
        doc = make(arch, inputs, hidden, outputs, lookback, count, seed)
        path = os.path.join(OUT, name)
        with open(path + ".tmp", "w") as f:
            json.dump(doc, f)
            f.write("\n")
        os.replace(path + ".tmp", path)
        print("wrote", os.path.relpath(path, os.path.join(HERE, "..", "..")))


if __name__ == "__main__":
    main()
