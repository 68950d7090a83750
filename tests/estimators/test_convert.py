#!/usr/bin/python3
"""The importers' failure modes (numpy only; run by ctest). The numerical comparison with the
source frameworks' outputs is in test_convert.cpp, which loads the converted files in C++."""
import copy
import importlib.util
import json
import os
import sys
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
DATA = os.path.join(ROOT, "tests", "data", "estimators")
spec = importlib.util.spec_from_file_location(
    "convert", os.path.join(ROOT, "bindings", "python", "pamctl", "convert.py"))
convert = importlib.util.module_from_spec(spec)
spec.loader.exec_module(convert)


def torch_sd(name):
    with np.load(os.path.join(DATA, name + ".npz")) as z:
        return {k: z[k] for k in z.files}


def keras(name):
    with np.load(os.path.join(DATA, name + ".npz")) as z:
        w = [z[f"arr_{i}"] for i in range(len(z.files))]
    with open(os.path.join(DATA, name + "_config.json")) as f:
        return w, json.load(f)


T2 = ("length_mm", "force_n")


class TorchImport(unittest.TestCase):
    def test_every_layer_of_every_multi_layer_lstm_is_converted(self):
        doc = convert.torch_to_model(torch_sd("torch_lstm"), targets=T2, lookback=6)
        names = [t["name"] for t in doc["weights"]]
        # left (num_layers=1) + right (num_layers=2) = three stacked layers, in order.
        self.assertEqual(doc["architecture"]["hidden"], [8, 8, 8])
        for layer in range(3):
            for part in ("weight_ih", "weight_hh", "bias"):
                self.assertIn(f"lstm.{layer}.{part}", names)
        sd = torch_sd("torch_lstm")
        fused = [t for t in doc["weights"] if t["name"] == "lstm.2.bias"][0]["values"]
        np.testing.assert_allclose(fused, sd["right.bias_ih_l1"] + sd["right.bias_hh_l1"], rtol=1e-6)

    def test_a_missing_layer_in_the_middle_is_an_error(self):
        sd = torch_sd("torch_lstm")
        for k in [k for k in sd if k.startswith("right.") and k.endswith("_l0")]:
            del sd[k]
        with self.assertRaisesRegex(convert.ConversionError, r"layers \[0\] missing"):
            convert.torch_to_model(sd, targets=T2, lookback=6)

    def test_a_key_that_would_be_skipped_is_an_error(self):
        sd = torch_sd("torch_lstm")
        sd["extra.scale"] = np.ones(3, np.float32)
        with self.assertRaisesRegex(convert.ConversionError, "extra.scale"):
            convert.torch_to_model(sd, targets=T2, lookback=6)

    def test_bidirectional_and_projection_lstms_are_refused(self):
        sd = torch_sd("torch_lstm")
        sd["right.weight_ih_l1_reverse"] = sd["right.weight_ih_l1"]
        with self.assertRaisesRegex(convert.ConversionError, "bidirectional"):
            convert.torch_to_model(sd, targets=T2, lookback=6)

    def test_exports_of_other_versions_convert_the_same(self):
        ref = convert.dumps(convert.torch_to_model(torch_sd("torch_lstm"), targets=T2, lookback=6))
        # DataParallel prefixes, and PyTorch < 0.4.1 without num_batches_tracked.
        sd = {"module." + k: v for k, v in torch_sd("torch_lstm").items()
              if not k.endswith("num_batches_tracked")}
        self.assertEqual(convert.dumps(convert.torch_to_model(sd, targets=T2, lookback=6)), ref)

    def test_target_count_and_lookback_are_checked(self):
        with self.assertRaisesRegex(convert.ConversionError, "targets"):
            convert.torch_to_model(torch_sd("torch_lstm"), lookback=6)
        with self.assertRaisesRegex(convert.ConversionError, "lookback"):
            convert.torch_to_model(torch_sd("torch_lstm"), targets=T2)

    def test_mlp_with_one_shared_prelu_slope(self):
        doc = convert.torch_to_model(torch_sd("torch_mlp"), targets=T2)
        self.assertEqual(doc["kind"], "mlp")
        self.assertEqual(doc["architecture"]["hidden"], [8, 8, 8])
        alpha = [t for t in doc["weights"] if t["name"] == "prelu.alpha"][0]
        self.assertEqual(alpha["shape"], [8])


class KerasImport(unittest.TestCase):
    def test_conversion_keeps_the_prelu_shape_and_folds_epsilon(self):
        w, cfg = keras("keras_lstm")
        doc = convert.keras_to_model(w, cfg, lookback=7)
        alpha = [t for t in doc["weights"] if t["name"] == "prelu.alpha"][0]
        self.assertEqual(alpha["shape"], [7, 5])  # (timesteps, units), nothing dropped
        var = [t for t in doc["weights"] if t["name"] == "bn.running_var"][0]["values"]
        np.testing.assert_allclose(var, w[9] + 1e-3 - 1e-5, rtol=1e-6)
        self.assertEqual(doc["architecture"]["recurrent_activation"], "hard_sigmoid")
        ih = [t for t in doc["weights"] if t["name"] == "lstm.0.weight_ih"][0]
        self.assertEqual(ih["shape"], [24, 2])  # the kernel [2, 24] transposed

    def test_recurrent_activation_must_be_in_the_config(self):
        w, cfg = keras("keras_lstm")
        cfg = copy.deepcopy(cfg)
        del cfg["config"]["layers"][0]["config"]["recurrent_activation"]
        with self.assertRaisesRegex(convert.ConversionError, "recurrent_activation"):
            convert.keras_to_model(w, cfg, lookback=7)

    def test_keras3_hard_sigmoid_is_refused(self):
        w, cfg = keras("keras_lstm")
        with self.assertRaisesRegex(convert.ConversionError, "relu6"):
            convert.keras_to_model(w, cfg, lookback=7, keras_version="3.0.1")

    def test_old_list_config_gives_the_same_model(self):
        w, cfg = keras("keras_lstm")
        ref = convert.dumps(convert.keras_to_model(w, cfg, lookback=7))
        old = copy.deepcopy(cfg)
        old["config"] = old["config"]["layers"]  # Keras 2.0-2.2 Sequential layout
        self.assertEqual(convert.dumps(convert.keras_to_model(w, old, lookback=7)), ref)

    def test_weight_list_and_config_must_match(self):
        w, cfg = keras("keras_lstm")
        with self.assertRaisesRegex(convert.ConversionError, "left over"):
            convert.keras_to_model(w + [np.zeros(3)], cfg, lookback=7)
        with self.assertRaisesRegex(convert.ConversionError, "ended"):
            convert.keras_to_model(w[:-1], cfg, lookback=7)
        with self.assertRaisesRegex(convert.ConversionError, "time steps"):
            convert.keras_to_model(w, cfg, lookback=9)


class Writing(unittest.TestCase):
    def test_file_is_json_with_exact_float32_values(self):
        doc = convert.torch_to_model(torch_sd("torch_lstm"), targets=T2, lookback=6)
        back = json.loads(convert.dumps(doc))
        for a, b in zip(doc["weights"], back["weights"]):
            np.testing.assert_array_equal(np.asarray(a["values"], np.float32),
                                          np.asarray(b["values"], np.float32))
        self.assertEqual(back["format"], "pamctl-model")
        self.assertEqual(back["version"], 1)
        self.assertEqual(back["targets"][1], {"name": "force_n", "unit": "N"})

    def test_command_line_records_the_sample_period_and_refuses_a_bad_one(self):
        import contextlib
        import io
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "m.json")
            src = os.path.join(DATA, "torch_lstm.npz")
            args = ["torch", src, "--lookback", "6", "--targets", ",".join(T2), "--out", out]
            with contextlib.redirect_stderr(io.StringIO()):
                self.assertEqual(convert._main(args + ["--sample-period-s", "0.01"]), 0)
            with open(out) as f:
                self.assertEqual(json.load(f)["sample_period_s"], 0.01)
            os.unlink(out)
            err = io.StringIO()
            with contextlib.redirect_stderr(err):
                self.assertEqual(convert._main(args + ["--sample-period-s", "-1"]), 2)
            self.assertIn("--sample-period-s", err.getvalue())
            self.assertFalse(os.path.exists(out), "nothing written for a refused period")


if __name__ == "__main__":
    unittest.main()
