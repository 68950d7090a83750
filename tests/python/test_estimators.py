"""Estimators from Python: training (same options as `pamctl train`), prediction, streaming,
model files, evaluation."""
import json
import os
import subprocess

import numpy as np
import pytest

import pamctl

COLUMNS = ["pressure_kpa", "fiber", "length_mm"]
# A small network that trains in a second or two.
TINY = dict(preset="fast", epochs=3, hidden=8, layers=1, seed=3, threads=1)


@pytest.fixture(scope="module")
def sim_paths(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim")
    train = pamctl.simulate_set("train", pamctl.SimulateOptions(seed=11))
    # a quarter of each run keeps the tests short
    keep = np.zeros(len(train), bool)
    for r in train.runs():
        keep[r.begin:r.begin + (r.end - r.begin) // 4] = True
    cols = {k: v[keep] for k, v in train.to_dict().items()}
    small = pamctl.Dataset(cols, metadata=train.metadata)
    paths = {"train": str(d / "train.csv")}
    small.write(paths["train"])
    return paths


@pytest.fixture(scope="module")
def data(sim_paths):
    return pamctl.read_rig_logs([sim_paths["train"]], COLUMNS)


@pytest.fixture(scope="module")
def neural(data):
    """Skips when this build has no neural-network training engine yet."""
    try:
        pamctl.train_estimator("mlp", data, **dict(TINY, epochs=1))
    except pamctl.ConfigError as e:
        if "no neural-network engine" in str(e):
            pytest.skip(str(e))
        raise
    return True


def test_linear_is_least_squares_of_eq2(data):
    model, summary = pamctl.train_estimator("linear", data, filter=1)
    assert isinstance(model, pamctl.LinearEstimator) and model.kind() == "linear"
    assert summary.epochs_run == 0 and len(summary.history["epoch"]) == 0
    # Eq. 2: l = a s + b p + c, fitted independently with numpy
    d = data.to_dict()
    a = np.column_stack([d["pressure_kpa"], d["fiber"], np.ones(len(data))])
    coef, *_ = np.linalg.lstsq(a, d["length_mm"], rcond=None)
    np.testing.assert_allclose(model.coefficients[0], coef[:2], rtol=1e-6)
    np.testing.assert_allclose(model.intercept, coef[2:], rtol=1e-6)
    np.testing.assert_allclose(model.predict(data), a @ coef, atol=1e-6)


@pytest.mark.parametrize("kind", ["linear", "lstm"])
def test_predict_equals_streaming_update_run_by_run(kind, data, request):
    if kind == "lstm":
        request.getfixturevalue("neural")
        model, _ = pamctl.train_estimator("lstm", data, lookback=5, **TINY)
    else:  # the moving-average filter gives the linear model a 3-sample memory
        model, _ = pamctl.train_estimator("linear", data, filter=3)
    batch = model.predict(data)
    p, f = data["pressure_kpa"], data["fiber"]
    for r in data.runs()[:3]:
        model.reset()
        stream, status = model.update_many(p[r.begin:r.end], f[r.begin:r.end])
        np.testing.assert_allclose(stream, batch[r.begin:r.end], rtol=1e-5, atol=1e-4)
        assert pamctl.Status(int(status[0])) == pamctl.Status.WARMING_UP
        assert pamctl.Status(int(status[-1])) == pamctl.Status.OK
    model.reset()
    e, outs = model.update_inputs([p[0], f[0]])
    assert outs.shape == (1,) and outs[0] == pytest.approx(e.length_mm)
    assert model.input_names() == ["pressure_kpa", "fiber"]
    assert list(model.predict_targets(data)) == ["length_mm"]


@pytest.mark.parametrize("kind", ["linear", "mlp"])
def test_same_options_as_the_command_line_give_the_same_model(kind, tmp_path, sim_paths, data,
                                                              request):
    tool = os.environ.get("PAMCTL_TOOL")
    if not tool or not os.path.exists(tool):
        pytest.skip("the pamctl tool is not built")
    if kind == "mlp":
        request.getfixturevalue("neural")
    cli_model = tmp_path / "cli.json"
    subprocess.run([tool, "train", "--model", kind, "--data", sim_paths["train"], "--out",
                    str(cli_model), "--preset", "fast", "--epochs", "3", "--hidden", "8",
                    "--layers", "1", "--seed", "3", "--threads", "1", "--filter", "2"],
                   check=True, capture_output=True, timeout=300)
    here, _ = pamctl.train_estimator(kind, data, filter=2, **TINY)
    there = pamctl.load_estimator(str(cli_model))
    np.testing.assert_array_equal(here.predict(data), there.predict(data))
    # The tool records where its file came from; a library-trained model has nothing recorded.
    prov = there.info["provenance"]
    assert prov["command"].startswith("pamctl train --model " + kind)
    assert prov["inputs"][0]["path"] == sim_paths["train"]
    assert prov["inputs"][0]["role"] == "data" and prov["inputs"][0]["rows"] == len(data)
    assert here.info["provenance"] is None


@pytest.mark.parametrize("kind", ["linear", "mlp"])
def test_save_load_round_trip_and_info(kind, tmp_path, data, request):
    if kind == "mlp":
        request.getfixturevalue("neural")
    model, _ = pamctl.train_estimator(kind, data, **TINY)
    path = str(tmp_path / "model.json")
    model.save(path)
    back = pamctl.load_estimator(path)
    assert isinstance(back, pamctl.ModelEstimator)
    assert back.info["kind"] == kind and back.info["inputs"] == ["pressure_kpa", "fiber"]
    np.testing.assert_array_equal(back.predict(data), model.predict(data))
    again = pamctl.parse_estimator(open(path).read(), "mem.json")
    assert again.kind() == kind


def test_training_history_log_and_callback(tmp_path, data, neural):
    seen = []
    log = str(tmp_path / "train_log_lstm.csv")
    _, summary = pamctl.train_estimator("lstm", data, lookback=5, on_epoch=seen.append, log=log,
                                        **TINY)
    assert [e["epoch"] for e in seen] == [1, 2, 3]
    h = summary.history
    np.testing.assert_array_equal(h["epoch"], [1, 2, 3])
    assert summary.best_epoch in (1, 2, 3)
    assert summary.best_val_rmse == pytest.approx(h["val_rmse"][summary.best_epoch - 1])
    from pamctl import plot
    t = plot.read_table(log)
    np.testing.assert_allclose(t["val_rmse_mm"], h["val_rmse"], rtol=1e-6)


def test_fine_tuning_starts_from_the_model_and_keeps_its_architecture(data, neural):
    model, _ = pamctl.train_estimator("lstm", data, lookback=5, **TINY)
    # 0 epochs: the model back unchanged, with its validation RMSE on the data.
    same, summary = pamctl.train_estimator("lstm", data, init=model, preset="fast", epochs=0,
                                           threads=1)
    np.testing.assert_array_equal(same.predict(data), model.predict(data))
    assert summary.best_epoch == 0
    assert summary.init_val_rmse == pytest.approx(summary.best_val_rmse)
    tuned, summary = pamctl.train_estimator("lstm", data, init=model, preset="fast", epochs=2,
                                            lr=1e-3, threads=1)
    assert summary.best_val_rmse <= summary.init_val_rmse
    assert tuned.info["training"]["start"] == "init model (fine-tuned)"
    with pytest.raises(pamctl.ConfigError, match="hidden"):
        pamctl.train_estimator("lstm", data, init=model, hidden=16, epochs=1)
    with pytest.raises(pamctl.ConfigError, match="init"):
        pamctl.train_estimator("mlp", data, init=model, epochs=1)


def test_exception_in_on_epoch_stops_training(data, neural):
    calls = []

    def stop_at_two(e):
        calls.append(e["epoch"])
        if e["epoch"] == 2:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        pamctl.train_estimator("mlp", data, on_epoch=stop_at_two,
                               **dict(TINY, epochs=20))
    assert calls == [1, 2]


def test_bad_settings_and_model_files(tmp_path, data):
    with pytest.raises(pamctl.ConfigError) as e:
        pamctl.train_estimator("mlp", data, lr=-1.0)
    assert "lr" in e.value.field
    with pytest.raises(pamctl.ConfigError, match="preset"):
        pamctl.train_estimator("mlp", data, preset="slow")
    with pytest.raises(pamctl.ConfigError, match="model"):
        pamctl.train_estimator("gru", data)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "pamctl-model", "version": 1, "kind": "mlp"}))
    with pytest.raises(pamctl.ModelError) as e:
        pamctl.load_estimator(str(bad))
    assert e.value.file == str(bad)
    with pytest.raises(pamctl.DataError, match="fiber"):
        pamctl.train_estimator("linear", pamctl.Dataset({"time_s": [0.0, 0.1],
                                                         "pressure_kpa": [1.0, 2.0],
                                                         "length_mm": [99.0, 98.0]}))


@pytest.mark.parametrize("kind", ["linear", "lstm"])
def test_evaluate_matches_an_independent_rmse(kind, data, request):
    if kind == "lstm":
        request.getfixturevalue("neural")
    model, _ = pamctl.train_estimator(kind, data, lookback=5, **TINY)
    excluded = model.lookback() - 1
    ev = pamctl.evaluate(model, data)
    assert ev["excluded_per_run"] == excluded
    est, truth = model.predict(data), data["length_mm"]
    keep = np.ones(len(data), bool)
    for r in data.runs():
        keep[r.begin:r.begin + excluded] = False
    want = np.sqrt(np.mean((est[keep] - truth[keep]) ** 2))
    t = ev["targets"][0]
    assert t["name"] == "length_mm" and t["rmse"] == pytest.approx(want, rel=1e-9)
    step = keep & (data["pattern"] == "step")
    assert t["by_group"]["step"] == pytest.approx(
        np.sqrt(np.mean((est[step] - truth[step]) ** 2)), rel=1e-9)
    assert pamctl.rmse([1.0, np.nan], [0.0, 3.0]) == 1.0


def test_sensor_checks_refuse_implausible_streams_but_not_offline_data(data):
    model, _ = pamctl.train_estimator("linear", data)
    lo, hi = model.input_range
    p = data["pressure_kpa"]
    # the learned range brackets the training data, widened by the default 25 % of the span
    assert lo[0] < p.min() and hi[0] > p.max()
    assert hi[0] - lo[0] == pytest.approx(1.5 * (p.max() - p.min()), rel=1e-6)
    ok = model.update(pamctl.Sample(time_s=0.0, pressure_kpa=100.0, fiber=1.5))
    assert ok.status.usable
    bad = model.update(pamctl.Sample(time_s=0.1, pressure_kpa=hi[0] + 50.0, fiber=1.5))
    assert bad.status == pamctl.Status.OUT_OF_RANGE and not bad.status.usable
    assert bad.length_mm == ok.length_mm  # held
    assert str(bad.status) == "out_of_range"
    assert pamctl.status_from_string("sensor_frozen") == pamctl.Status.SENSOR_FROZEN
    # offline, a recording beyond the range is counted and extrapolated, not held
    cols = data.to_dict()
    cols["pressure_kpa"] = cols["pressure_kpa"].copy()
    cols["pressure_kpa"][5:9] = hi[0] + 50.0
    odd = pamctl.Dataset(cols, metadata=data.metadata)
    assert model.rows_out_of_range(odd) == 4
    assert np.all(np.diff(model.predict(odd)[4:10]) != 0.0)
    checks = pamctl.SensorCheckSettings()
    checks.check_range = False
    model.set_sensor_checks(checks)
    assert model.rows_out_of_range(odd) == 0
    assert model.update(pamctl.Sample(time_s=0.2, pressure_kpa=hi[0] + 50.0, fiber=1.5)).status.usable
    checks.frozen_after_s = -1.0
    with pytest.raises(pamctl.ConfigError, match="frozen_after_s"):
        model.set_sensor_checks(checks)
