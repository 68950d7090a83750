#!/usr/bin/python3
"""Golden data for the importers (bindings/python/pamctl/convert.py). Run by hand:

    /usr/bin/python3 tests/golden/make_convert_golden.py   # needs python3-torch for the torch part

Writes to tests/data/estimators/:
  torch_lstm.npz / torch_mlp.npz  the state_dicts of small models of the paper's architecture
  torch_lstm.json / torch_mlp.json windows (normalised) and PyTorch's outputs for them
  keras_lstm.npz + keras_lstm_config.json  a Keras 2 weight list and model config (LSTM with
      hard_sigmoid, BatchNorm eps 1e-3, PReLU alpha of shape (timesteps, units))
  keras_lstm.json  windows and the outputs of keras_reference.py, an independent numpy
      implementation of Keras' semantics (Keras itself is not available here)
CI only reads these files; it needs neither torch nor Keras.
"""
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "data", "estimators")
sys.path.insert(0, HERE)
import keras_reference  # noqa: E402


def write_case(name, windows, outputs, lookback, n_in, n_out):
    with open(os.path.join(OUT, name + ".json"), "w") as f:
        json.dump({"lookback": lookback, "inputs": n_in, "outputs": n_out,
                   "windows": np.asarray(windows, np.float64).reshape(len(windows), -1).tolist(),
                   "expected": np.asarray(outputs, np.float64).tolist()}, f)


def torch_cases():
    import torch
    from torch import nn

    torch.manual_seed(7)
    n_in, h, n_out, lookback, count = 2, 8, 2, 6, 5

    class PaperLstm(nn.Module):
        # Figure 7: LSTM block 1 (one layer) + LSTM block 2 (num_layers=2), BN, PReLU, dense.
        def __init__(self):
            super().__init__()
            self.left = nn.LSTM(n_in, h, num_layers=1, batch_first=True)
            self.right = nn.LSTM(h, h, num_layers=2, batch_first=True)
            self.bn = nn.BatchNorm1d(h)
            self.act = nn.PReLU(h)
            self.fc = nn.Linear(h, n_out)

        def forward(self, x):
            y, _ = self.left(x)
            y, _ = self.right(y)
            return self.fc(self.act(self.bn(y[:, -1])))

    class PaperMlp(nn.Module):
        def __init__(self):
            super().__init__()
            self.body = nn.Sequential(nn.Linear(n_in, h), nn.Tanh(), nn.Linear(h, h), nn.Tanh(),
                                      nn.Linear(h, h), nn.Tanh())
            self.bn = nn.BatchNorm1d(h)
            self.act = nn.PReLU()  # one shared slope
            self.out = nn.Linear(h, n_out)

        def forward(self, x):
            return self.out(self.act(self.bn(self.body(x[:, -1]))))

    for name, model, lb in (("torch_lstm", PaperLstm(), lookback), ("torch_mlp", PaperMlp(), 1)):
        # Non-trivial BatchNorm statistics and slopes: a few training-mode passes, then eval.
        model.train()
        with torch.no_grad():
            for _ in range(5):
                model(torch.randn(16, lb, n_in) * 1.5 + 0.3)
            model.act.weight.uniform_(0.05, 0.6)
            model.bn.weight.uniform_(0.5, 1.5)
            model.bn.bias.uniform_(-0.3, 0.3)
        model.eval()
        x = torch.randn(count, lb, n_in)
        with torch.no_grad():
            y = model(x)
        np.savez(os.path.join(OUT, name + ".npz"),
                 **{k: v.detach().numpy() for k, v in model.state_dict().items()})
        write_case(name, x.numpy(), y.numpy(), lb, n_in, n_out)
        print(name, "keys:", list(model.state_dict().keys()))


def keras_case():
    rng = np.random.default_rng(11)
    n_in, h1, h2, n_out, lookback, count = 2, 6, 5, 1, 7, 5
    weights = [
        rng.normal(0, 0.5, (n_in, 4 * h1)), rng.normal(0, 0.5, (h1, 4 * h1)), rng.normal(0, 0.3, 4 * h1),
        rng.normal(0, 0.5, (h1, 4 * h2)), rng.normal(0, 0.5, (h2, 4 * h2)), rng.normal(0, 0.3, 4 * h2),
        rng.uniform(0.5, 1.5, h2), rng.normal(0, 0.2, h2), rng.normal(0, 0.2, h2), rng.uniform(0.01, 0.2, h2),
        rng.uniform(0.05, 0.5, (lookback, h2)),  # PReLU alpha (timesteps, units), rows differ
        rng.normal(0, 0.5, (h2, n_out)), rng.normal(0, 0.1, n_out),
    ]
    weights = [w.astype(np.float32) for w in weights]
    config = {"class_name": "Sequential", "keras_version": "2.2.4", "backend": "tensorflow",
              "config": {"name": "paper_lstm", "layers": [
                  {"class_name": "LSTM", "config": {"name": "lstm_1", "units": h1,
                   "activation": "tanh", "recurrent_activation": "hard_sigmoid",
                   "return_sequences": True, "use_bias": True,
                   "batch_input_shape": [None, lookback, n_in]}},
                  {"class_name": "LSTM", "config": {"name": "lstm_2", "units": h2,
                   "activation": "tanh", "recurrent_activation": "hard_sigmoid",
                   "return_sequences": True, "use_bias": True}},
                  {"class_name": "BatchNormalization", "config": {"name": "bn", "axis": -1,
                   "momentum": 0.99, "epsilon": 0.001, "center": True, "scale": True}},
                  {"class_name": "PReLU", "config": {"name": "prelu", "shared_axes": None}},
                  {"class_name": "Dense", "config": {"name": "dense_1", "units": n_out,
                   "activation": "linear", "use_bias": True}}]}}
    x = rng.normal(0, 1, (count, lookback, n_in)).astype(np.float32)
    y = keras_reference.forward(weights, config, x)[:, -1, :]  # the sequence's last step
    np.savez(os.path.join(OUT, "keras_lstm.npz"), *weights)
    with open(os.path.join(OUT, "keras_lstm_config.json"), "w") as f:
        json.dump(config, f, indent=1)
    write_case("keras_lstm", x, y, lookback, n_in, n_out)


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    keras_case()
    try:
        import torch  # noqa: F401
    except ImportError:
        print("python3-torch not installed: torch golden files not regenerated", file=sys.stderr)
        sys.exit(0)
    torch_cases()
