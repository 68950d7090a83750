"""Convert networks trained in PyTorch or Keras into a pamctl model file.

Plain Python + numpy: neither torch nor Keras is needed to convert. The result is the JSON model
file of docs/model-format.md, loadable by ``pamctl::load_estimator`` and the ``pamctl`` tool.

PyTorch: pass the ``state_dict`` as a mapping name -> array, e.g. saved with::

    np.savez("state.npz", **{k: v.detach().cpu().numpy() for k, v in model.state_dict().items()})

Recognised modules, in registration order: any number of ``torch.nn.LSTM`` modules (each with
any ``num_layers``; every ``weight_ih_l<k>`` of every module becomes one stacked layer), or, for
an MLP, ``torch.nn.Linear`` layers (all but the last are the tanh hidden layers); then optionally
``BatchNorm1d`` and ``PReLU``; the last ``Linear`` is the output. Every key must be used: a key
left over (a skipped layer) is an error, never silently dropped.

Keras: pass ``model.get_weights()`` (a list of arrays) and the model's config (``json.loads(
model.to_json())``, Keras 2.x Sequential or functional, or the older list-of-layers form).
Recognised layers: InputLayer, LSTM, Dense, BatchNormalization, PReLU, Dropout (no-op at
inference). The recurrent activation is read from the config (old Keras defaulted to
``hard_sigmoid``); Keras 3's hard_sigmoid (relu6(x + 3) / 6) differs from Keras 2's
(clip(0.2 x + 0.5, 0, 1)) and is refused.

Facts the conversion relies on (docs/model-format.md has the details):
  * PyTorch ``weight_ih`` rows are in gate order i, f, g, o, which is Keras' i, f, c, o, so a
    Keras kernel [D, 4H] is ``weight_ih`` transposed; the fused bias is ``bias_ih + bias_hh``
    (Keras has one bias).
  * pamctl's BatchNorm uses eps = 1e-5 (PyTorch's). A Keras epsilon (default 1e-3) is folded
    into the running variance: var' = var + eps_keras - 1e-5, which gives the same output. The
    running variance is used as stored (PyTorch stores the unbiased estimate; for inference it is
    simply the value divided by). Momentum only matters for training and is not converted.
  * A Keras PReLU after a sequence layer has alpha of shape (timesteps, units) unless
    ``shared_axes=[1]``; the shape is stored as is (timesteps must equal the lookback) and the
    loader uses the last step's row, the only one that reaches the output.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from typing import Any, Dict, List, Mapping, Optional, Sequence

import numpy as np

try:
    from .output import check_outputs, write_output
except ImportError:  # run as a script: python3 convert.py ...
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from pamctl.output import check_outputs, write_output

FORMAT_NAME = "pamctl-model"
FORMAT_VERSION = 1
PAMCTL_BN_EPS = 1e-5


class ConversionError(ValueError):
    """The source network cannot be converted; the message names the key or layer."""


_UNITS = [("_mm", "mm"), ("_kpa", "kPa"), ("_n", "N"), ("_s", "s"), ("_v", "V"),
          ("_deg", "deg"), ("_c", "degC"), ("_pa", "Pa"), ("_m", "m"), ("_hz", "Hz")]


def unit_from_name(name: str) -> str:
    """The unit a column name carries by its suffix (same rule as pamctl::unit_from_name)."""
    for suffix, unit in _UNITS:
        if len(name) > len(suffix) and name.endswith(suffix):
            return unit
    return ""


def _tensor(name: str, array: np.ndarray) -> Dict[str, Any]:
    a = np.asarray(array, dtype=np.float32)
    if not np.all(np.isfinite(a)):
        raise ConversionError(f"tensor {name}: non-finite values")
    shape = [int(d) for d in a.shape] if a.ndim > 0 else [1]
    return {"name": name, "shape": shape, "values": a.reshape(-1)}


def _header(kind: str, inputs: Sequence[str], targets: Sequence[str], lookback: int,
            filter_window: int, input_mean, input_std, target_mean, target_std,
            architecture: Dict[str, Any], source: str) -> Dict[str, Any]:
    def vec(v, n, what, positive=False):
        v = [float(x) for x in (np.zeros(n) if v is None and not positive else
                                np.ones(n) if v is None else np.asarray(v).reshape(-1))]
        if len(v) != n:
            raise ConversionError(f"{what}: expected {n} values, got {len(v)}")
        if not all(math.isfinite(x) for x in v) or (positive and not all(x > 0 for x in v)):
            raise ConversionError(f"{what}: expected finite{' positive' if positive else ''} values")
        return v
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "kind": kind,
        "inputs": [{"name": n, "unit": unit_from_name(n)} for n in inputs],
        "targets": [{"name": n, "unit": unit_from_name(n)} for n in targets],
        "preprocessing": {
            "filter": {"type": "moving_average", "window": int(filter_window)},
            "input_mean": vec(input_mean, len(inputs), "input_mean"),
            "input_std": vec(input_std, len(inputs), "input_std", True),
            "target_mean": vec(target_mean, len(targets), "target_mean"),
            "target_std": vec(target_std, len(targets), "target_std", True),
        },
        "lookback": int(lookback),
        "training": {"source": source, "converter": "bindings/python/pamctl/convert.py"},
        "architecture": architecture,
    }


# ------------------------------------------------------------------------------------------
# PyTorch


_LSTM_KEY = re.compile(r"^(.*?)(weight_ih|weight_hh|bias_ih|bias_hh|weight_hr)_l(\d+)(_reverse)?$")


def torch_to_model(state_dict: Mapping[str, Any], *, inputs: Sequence[str] = ("pressure_kpa", "fiber"),
                   targets: Sequence[str] = ("length_mm",), lookback: Optional[int] = None,
                   filter_window: int = 1, input_mean=None, input_std=None, target_mean=None,
                   target_std=None, kind: Optional[str] = None) -> Dict[str, Any]:
    """A model document from a PyTorch state_dict (name -> array).

    ``input_*``/``target_*``: the normalisation the network was trained with (z = (x - mean) /
    std), defaults 0 and 1. ``lookback``: window length (required for an LSTM; MLP: 1).
    """
    sd = {}
    for k, v in state_dict.items():
        k = k[len("module."):] if k.startswith("module.") else k  # DataParallel
        sd[k] = np.asarray(v)
    used = set()
    # num_batches_tracked exists since PyTorch 0.4.1 and is a training counter only.
    for k in sd:
        if k.endswith("num_batches_tracked"):
            used.add(k)

    # LSTM modules, in registration order, each with its layers l0..l{n-1}.
    modules: Dict[str, Dict[int, Dict[str, str]]] = {}
    for k in sd:
        m = _LSTM_KEY.match(k)
        if not m:
            continue
        prefix, what, layer, reverse = m.group(1), m.group(2), int(m.group(3)), m.group(4)
        if reverse:
            raise ConversionError(f"{k}: bidirectional LSTMs are not supported")
        if what == "weight_hr":
            raise ConversionError(f"{k}: LSTMs with projections (proj_size) are not supported")
        modules.setdefault(prefix, {}).setdefault(layer, {})[what] = k
    tensors: List[Dict[str, Any]] = []
    hidden: List[int] = []
    width = len(inputs)
    lstm_index = 0
    for prefix, layers in modules.items():
        n = max(layers) + 1
        missing = [i for i in range(n) if i not in layers]
        if missing:
            raise ConversionError(
                f"LSTM '{prefix or '<root>'}': layers {missing} missing (has weight_ih_l"
                f"{max(layers)}, so num_layers={n}); a layer must never be skipped")
        for i in range(n):
            keys = layers[i]
            for need in ("weight_ih", "weight_hh"):
                if need not in keys:
                    raise ConversionError(f"LSTM '{prefix}' layer {i}: missing {prefix}{need}_l{i}")
            w_ih, w_hh = sd[keys["weight_ih"]], sd[keys["weight_hh"]]
            h4 = w_ih.shape[0]
            if w_ih.ndim != 2 or h4 % 4 != 0:
                raise ConversionError(f"{keys['weight_ih']}: expected [4H, D], got {list(w_ih.shape)}")
            h = h4 // 4
            if w_ih.shape[1] != width:
                raise ConversionError(f"{keys['weight_ih']}: expected input width {width}, "
                                      f"got {w_ih.shape[1]}")
            if list(w_hh.shape) != [4 * h, h]:
                raise ConversionError(f"{keys['weight_hh']}: expected [{4*h}, {h}], got {list(w_hh.shape)}")
            bias = np.zeros(4 * h, dtype=np.float64)
            for b in ("bias_ih", "bias_hh"):
                if b in keys:
                    if sd[keys[b]].shape != (4 * h,):
                        raise ConversionError(f"{keys[b]}: expected [{4*h}]")
                    bias = bias + sd[keys[b]].astype(np.float64)
                    used.add(keys[b])
            used.update([keys["weight_ih"], keys["weight_hh"]])
            tensors += [_tensor(f"lstm.{lstm_index}.weight_ih", w_ih),
                        _tensor(f"lstm.{lstm_index}.weight_hh", w_hh),
                        _tensor(f"lstm.{lstm_index}.bias", bias)]
            hidden.append(h)
            width = h
            lstm_index += 1

    # BatchNorm: a prefix with running_mean.
    bn_prefixes = [k[: -len("running_mean")] for k in sd if k.endswith("running_mean")]
    if len(bn_prefixes) > 1:
        raise ConversionError(f"more than one BatchNorm: {bn_prefixes}")
    # Linear layers: 2-D "<p>weight" not part of LSTM/BN; PReLU: 1-D "<p>weight" without bias.
    linear: List[str] = []
    prelu: List[str] = []
    for k, v in sd.items():
        if k in used or not k.endswith("weight") or _LSTM_KEY.match(k):
            continue
        p = k[: -len("weight")]
        if p in bn_prefixes:
            continue
        if v.ndim == 2:
            linear.append(p)
        elif v.ndim == 1 and (p + "bias") not in sd:
            prelu.append(p)
    if not linear:
        raise ConversionError("no output Linear layer found")
    is_lstm = lstm_index > 0
    kind = kind or ("lstm" if is_lstm else "mlp")
    if kind == "lstm" and not is_lstm:
        raise ConversionError("kind lstm requested but the state_dict has no LSTM weights")
    if kind == "mlp" and is_lstm:
        raise ConversionError("kind mlp requested but the state_dict has LSTM weights")
    if is_lstm and len(linear) != 1:
        raise ConversionError(f"an LSTM model has one output Linear after the LSTMs, found {linear}")

    def take_linear(p: str, name: str, in_width: int) -> int:
        w = sd[p + "weight"]
        if w.shape[1] != in_width:
            raise ConversionError(f"{p}weight: expected input width {in_width}, got {w.shape[1]}")
        b = sd.get(p + "bias", np.zeros(w.shape[0]))
        used.update([p + "weight"] + ([p + "bias"] if p + "bias" in sd else []))
        tensors.extend([_tensor(name + ".weight", w), _tensor(name + ".bias", b)])
        return int(w.shape[0])

    if not is_lstm:
        for i, p in enumerate(linear[:-1]):
            width = take_linear(p, f"dense.{i}", width)
            hidden.append(width)
        if not hidden:
            raise ConversionError("an MLP needs at least one hidden Linear before the output")
    batchnorm = bool(bn_prefixes)
    if batchnorm:
        p = bn_prefixes[0]
        parts = {}
        for what in ("weight", "bias", "running_mean", "running_var"):
            key = p + what
            if key not in sd:
                raise ConversionError(f"BatchNorm '{p}': missing {key}")
            if sd[key].shape != (width,):
                raise ConversionError(f"{key}: expected [{width}], got {list(sd[key].shape)}")
            parts[what] = sd[key]
            used.add(key)
        tensors += [_tensor("bn.weight", parts["weight"]), _tensor("bn.bias", parts["bias"]),
                    _tensor("bn.running_mean", parts["running_mean"]),
                    _tensor("bn.running_var", parts["running_var"])]
    if len(prelu) > 1:
        raise ConversionError(f"more than one PReLU: {prelu}")
    if prelu:
        a = sd[prelu[0] + "weight"].reshape(-1)
        if a.size == 1:  # PReLU() shares one slope: the same slope for every unit
            a = np.full(width, a[0])
        if a.size != width:
            raise ConversionError(f"{prelu[0]}weight: expected 1 or {width} slopes, got {a.size}")
        used.add(prelu[0] + "weight")
        tensors.append(_tensor("prelu.alpha", a))
    outputs = take_linear(linear[-1], "out", width)
    if outputs != len(targets):
        raise ConversionError(f"the output layer has {outputs} outputs but {len(targets)} targets are named")
    left = sorted(set(sd) - used)
    if left:
        raise ConversionError(f"state_dict keys not converted (a layer would be lost): {left}")
    if is_lstm and not lookback:
        raise ConversionError("an LSTM model needs lookback (the window length it was trained on)")
    arch = {"type": kind, "hidden": hidden, "batchnorm": batchnorm, "batchnorm_eps": PAMCTL_BN_EPS,
            "prelu": bool(prelu), "recurrent_activation": "sigmoid",
            "output": "last step of the window"}
    doc = _header(kind, inputs, targets, lookback if is_lstm else 1, filter_window, input_mean,
                  input_std, target_mean, target_std, arch, "pytorch state_dict")
    doc["weights"] = tensors
    return doc


# ------------------------------------------------------------------------------------------
# Keras


def _keras_layers(config: Mapping[str, Any]) -> List[Dict[str, Any]]:
    if isinstance(config, list):  # Keras 2.0-2.2 Sequential: the config is the layer list
        return list(config)
    if "config" in config and "class_name" in config:
        inner = config["config"]
        if isinstance(inner, list):
            return list(inner)
        if "layers" in inner:
            return list(inner["layers"])
    if "layers" in config:
        return list(config["layers"])
    raise ConversionError("unrecognised Keras config: expected model.to_json()'s structure")


def keras_to_model(weights: Sequence[Any], config: Mapping[str, Any], *,
                   inputs: Sequence[str] = ("pressure_kpa", "fiber"),
                   targets: Sequence[str] = ("length_mm",), lookback: Optional[int] = None,
                   filter_window: int = 1, input_mean=None, input_std=None, target_mean=None,
                   target_std=None, keras_version: Optional[str] = None) -> Dict[str, Any]:
    """A model document from ``model.get_weights()`` and the model's config."""
    version = keras_version or (config.get("keras_version") if isinstance(config, dict) else None)
    major = int(str(version).split(".")[0]) if version else 2
    ws = [np.asarray(w) for w in weights]
    pos = 0

    def take(layer_name: str, what: str) -> np.ndarray:
        nonlocal pos
        if pos >= len(ws):
            raise ConversionError(f"layer '{layer_name}': weight list ended before its {what}")
        w = ws[pos]
        pos += 1
        return w

    tensors: List[Dict[str, Any]] = []
    hidden: List[int] = []
    width = len(inputs)
    n_lstm = 0
    dense_layers: List[Dict[str, Any]] = []
    batchnorm = False
    prelu = False
    rec_act = None
    kind = None
    seen_head = False
    for layer in _keras_layers(config):
        cls = layer.get("class_name")
        cfg = layer.get("config", {})
        name = cfg.get("name", cls)
        if cls == "InputLayer" or cls == "Dropout":
            continue
        if cls == "LSTM":
            if seen_head:
                raise ConversionError(f"layer '{name}': an LSTM after the dense head is not supported")
            kind = "lstm"
            for opt, ok in (("go_backwards", False), ("stateful", False)):
                if cfg.get(opt, False) != ok:
                    raise ConversionError(f"layer '{name}': {opt}={cfg.get(opt)} is not supported")
            if cfg.get("activation", "tanh") != "tanh":
                raise ConversionError(f"layer '{name}': activation {cfg.get('activation')} (only tanh)")
            if "recurrent_activation" not in cfg:
                raise ConversionError(f"layer '{name}': the config lacks recurrent_activation "
                                      "(old Keras defaulted to hard_sigmoid); add it explicitly")
            ra = cfg["recurrent_activation"]
            if ra == "hard_sigmoid" and major >= 3:
                raise ConversionError(f"layer '{name}': Keras {version} hard_sigmoid is relu6(x+3)/6, "
                                      "not Keras 2's clip(0.2x+0.5); not supported")
            if ra not in ("sigmoid", "hard_sigmoid"):
                raise ConversionError(f"layer '{name}': recurrent_activation {ra} not supported")
            if rec_act is not None and ra != rec_act:
                raise ConversionError(f"layer '{name}': all LSTM layers must share one recurrent activation")
            rec_act = ra
            h = int(cfg["units"])
            kernel = take(name, "kernel")
            rec = take(name, "recurrent_kernel")
            bias = take(name, "bias") if cfg.get("use_bias", True) else np.zeros(4 * h)
            if list(kernel.shape) != [width, 4 * h]:
                raise ConversionError(f"layer '{name}': kernel expected [{width}, {4*h}], got {list(kernel.shape)}")
            if list(rec.shape) != [h, 4 * h]:
                raise ConversionError(f"layer '{name}': recurrent_kernel expected [{h}, {4*h}], got {list(rec.shape)}")
            if list(bias.shape) != [4 * h]:
                raise ConversionError(f"layer '{name}': bias expected [{4*h}], got {list(bias.shape)}")
            # Keras gate blocks i, f, c, o are PyTorch's i, f, g, o: a transpose is all it takes.
            tensors += [_tensor(f"lstm.{n_lstm}.weight_ih", kernel.T),
                        _tensor(f"lstm.{n_lstm}.weight_hh", rec.T),
                        _tensor(f"lstm.{n_lstm}.bias", bias)]
            hidden.append(h)
            width = h
            n_lstm += 1
        elif cls == "Dense":
            kernel = take(name, "kernel")
            bias = take(name, "bias") if cfg.get("use_bias", True) else np.zeros(kernel.shape[1])
            if kernel.ndim != 2 or kernel.shape[0] != width:
                raise ConversionError(f"layer '{name}': kernel expected [{width}, units], got {list(kernel.shape)}")
            dense_layers.append({"name": name, "act": cfg.get("activation", "linear"),
                                 "kernel": kernel, "bias": bias})
            width = int(kernel.shape[1])
            if batchnorm or prelu:
                seen_head = True
        elif cls == "BatchNormalization":
            axis = cfg.get("axis", -1)
            axis = axis[0] if isinstance(axis, list) and len(axis) == 1 else axis
            if axis not in (-1, 2, 1):
                raise ConversionError(f"layer '{name}': axis {axis} (expected the feature axis)")
            gamma = take(name, "gamma") if cfg.get("scale", True) else np.ones(width)
            beta = take(name, "beta") if cfg.get("center", True) else np.zeros(width)
            mean = take(name, "moving_mean")
            var = take(name, "moving_variance")
            eps = float(cfg.get("epsilon", 1e-3))
            for what, v in (("gamma", gamma), ("beta", beta), ("moving_mean", mean), ("moving_variance", var)):
                if list(v.shape) != [width]:
                    raise ConversionError(f"layer '{name}': {what} expected [{width}], got {list(v.shape)}")
            folded = var.astype(np.float64) + eps - PAMCTL_BN_EPS
            if np.any(folded <= 0):
                raise ConversionError(f"layer '{name}': epsilon {eps} cannot be folded into the variance")
            tensors += [_tensor("bn.weight", gamma), _tensor("bn.bias", beta),
                        _tensor("bn.running_mean", mean), _tensor("bn.running_var", folded)]
            batchnorm = True
        elif cls == "PReLU":
            alpha = take(name, "alpha")
            shared = cfg.get("shared_axes")
            # After a sequence layer alpha is (timesteps, units), or (1, units) with shared_axes
            # [1]; stored with its shape, never cut here.
            if alpha.ndim == 1 and alpha.shape[0] == width:
                pass
            elif alpha.ndim == 2 and alpha.shape[1] == width:
                if shared not in (None, [1]) or (shared == [1] and alpha.shape[0] != 1):
                    raise ConversionError(f"layer '{name}': alpha {list(alpha.shape)} with shared_axes {shared}")
                if alpha.shape[0] != 1 and lookback is not None and alpha.shape[0] != lookback:
                    raise ConversionError(f"layer '{name}': alpha has {alpha.shape[0]} time steps, "
                                          f"the lookback is {lookback}")
            else:
                raise ConversionError(f"layer '{name}': alpha shape {list(alpha.shape)} for {width} units")
            tensors.append(_tensor("prelu.alpha", alpha))
            prelu = True
        else:
            raise ConversionError(f"layer '{name}': Keras layer {cls} is not supported")
    if pos != len(ws):
        raise ConversionError(f"{len(ws) - pos} weight arrays left over after the last layer "
                              "(config and weight list do not match)")
    if not dense_layers:
        raise ConversionError("no output Dense layer")
    out = dense_layers[-1]
    if out["act"] != "linear":
        raise ConversionError(f"layer '{out['name']}': the output Dense must be linear, is {out['act']}")
    if kind == "lstm":
        if len(dense_layers) != 1:
            raise ConversionError("an LSTM model has one Dense (the output) after the LSTMs")
    else:
        kind = "mlp"
        width = len(inputs)
        for i, d in enumerate(dense_layers[:-1]):
            if d["act"] != "tanh":
                raise ConversionError(f"layer '{d['name']}': MLP hidden layers are tanh, found {d['act']}")
            tensors.insert(2 * i, _tensor(f"dense.{i}.bias", d["bias"]))
            tensors.insert(2 * i, _tensor(f"dense.{i}.weight", d["kernel"].T))
            hidden.append(int(d["kernel"].shape[1]))
        if not hidden:
            raise ConversionError("an MLP needs at least one hidden Dense before the output")
    tensors += [_tensor("out.weight", out["kernel"].T), _tensor("out.bias", out["bias"])]
    if out["kernel"].shape[1] != len(targets):
        raise ConversionError(f"the output Dense has {out['kernel'].shape[1]} units but "
                              f"{len(targets)} targets are named")
    if kind == "lstm" and not lookback:
        raise ConversionError("an LSTM model needs lookback (the window length it was trained on)")
    arch = {"type": kind, "hidden": hidden, "batchnorm": batchnorm, "batchnorm_eps": PAMCTL_BN_EPS,
            "prelu": prelu, "recurrent_activation": rec_act or "sigmoid",
            "output": "last step of the window"}
    doc = _header(kind, inputs, targets, lookback if kind == "lstm" else 1, filter_window,
                  input_mean, input_std, target_mean, target_std, arch,
                  f"keras {version or '2.x'} weight list")
    doc["weights"] = tensors
    return doc


# ------------------------------------------------------------------------------------------
# Writing


def dumps(doc: Mapping[str, Any]) -> str:
    """The model document as JSON text (float32 values printed to round-trip exactly)."""
    head = {k: v for k, v in doc.items() if k != "weights"}
    text = json.dumps(head, indent=2)
    rows = []
    for t in doc["weights"]:
        values = ",".join(f"{float(x):.9g}" for x in np.asarray(t["values"], dtype=np.float32))
        rows.append(f'    {{"name": {json.dumps(t["name"])}, "shape": {json.dumps(t["shape"])}, '
                    f'"values": [{values}]}}')
    return text[:-2] + ',\n  "weights": [\n' + ",\n".join(rows) + "\n  ]\n}\n"


def save(doc: Mapping[str, Any], path: str) -> None:
    """Writes the model file by pamctl's data-safety rules (pamctl.output.write_output: a file
    is replaced atomically, a symlink followed, `-` is standard output)."""
    write_output(path, dumps(doc))


def _main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(description="Convert PyTorch or Keras weights to a pamctl model file")
    p.add_argument("source", choices=["torch", "keras"])
    p.add_argument("weights", help="torch: state_dict .npz; keras: .npz of get_weights() (arr_0...)")
    p.add_argument("--config", help="keras: model.to_json() output")
    p.add_argument("--out", required=True)
    p.add_argument("--lookback", type=int)
    p.add_argument("--filter", type=int, default=1, help="moving-average window used in training")
    p.add_argument("--inputs", default="pressure_kpa,fiber")
    p.add_argument("--targets", default="length_mm")
    p.add_argument("--normalisation", help="JSON {input_mean, input_std, target_mean, target_std}")
    p.add_argument("--sample-period-s", type=float,
                   help="sample period of the training data [s]; a faster stream is decimated to it")
    a = p.parse_args(argv)
    try:  # before any work, as every pamctl command
        check_outputs([("--out", a.out)], [("weights", a.weights), ("--config", a.config or ""),
                                           ("--normalisation", a.normalisation or "")])
    except OSError as e:
        print(f"convert: {e}", file=sys.stderr)
        return 2
    norm = {}
    if a.normalisation:
        with open(a.normalisation) as f:
            norm = json.load(f)
    common = dict(inputs=a.inputs.split(","), targets=a.targets.split(","), lookback=a.lookback,
                  filter_window=a.filter, input_mean=norm.get("input_mean"),
                  input_std=norm.get("input_std"), target_mean=norm.get("target_mean"),
                  target_std=norm.get("target_std"))
    try:
        with np.load(a.weights) as z:
            if a.source == "torch":
                doc = torch_to_model({k: z[k] for k in z.files}, **common)
            else:
                if not a.config:
                    raise ConversionError("keras: --config (model.to_json()) is required")
                with open(a.config) as f:
                    config = json.load(f)
                n = len(z.files)
                doc = keras_to_model([z[f"arr_{i}"] for i in range(n)], config, **common)
        if a.sample_period_s is not None:
            if not (math.isfinite(a.sample_period_s) and 0.0 < a.sample_period_s <= 3600.0):
                raise ConversionError(f"--sample-period-s: expected a period > 0 and <= 3600 s, "
                                      f"got {a.sample_period_s}")
            doc["sample_period_s"] = a.sample_period_s
        save(doc, a.out)
    except (ConversionError, OSError, KeyError) as e:
        print(f"convert: {e}", file=sys.stderr)
        return 2
    print(f"convert: wrote {a.out} ({doc['kind']}, {len(doc['weights'])} tensors)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(_main())
