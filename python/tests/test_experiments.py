"""fig6, fig4 and fig23 from Python equal the CLI's result files for the same configuration
(docs/python.md §7.4)."""

import numpy as np
import pytest

import activepi

FIG6 = dict(trials=2, iterations=2, criterion_repeats=1, test_episodes=2, strategies=["k=1", "AL"])
FIG6_FLAGS = ["--trials", "2", "--iterations", "2", "--criterion-repeats", "1", "--test-episodes", "2",
              "--strategies", "k=1,AL", "--set", "episodes=3", "--set", "ball.distance=1.0"]


def cli_run(cli, tmp_path, *args):
    out = tmp_path / "run"
    cli(*args, "--out", str(out), "--quiet", "--threads", "2")
    return out


def test_fig6_at_small_scale_equals_the_cli_curves_and_trials(cli, tmp_path):
    run = activepi.fig6(set={"episodes": 3, "ball.distance": 1.0}, threads=2, **FIG6)
    out = cli_run(cli, tmp_path, "batting", "fig6", *FIG6_FLAGS)
    for name in ["curves.csv", "trials.csv", "policies.csv", "claims.csv"]:
        assert run.text[name] == (out / name).read_text(), name
    assert run.config == (out / "config.toml").read_text()
    loaded = activepi.load(out, threads=2)
    assert loaded.files.keys() == run.files.keys() and loaded.config == run.config
    for name, table in run.files.items():
        assert loaded.text[name] == run.text[name], name
        assert table.dtype == loaded.files[name].dtype, name
        for field in table.dtype.names:
            assert np.array_equal(table[field], loaded.files[name][field], equal_nan=table.dtype[field].kind == "f")
    assert run.curves["mean"].dtype == np.float64 and run.curves["x"].dtype == np.int64
    assert run.files["claims.csv"]["p"].dtype == np.float64 and run.files["claims.csv"]["verdict"].dtype.kind == "U"
    assert run.curves["n"].tolist() == [2] * len(run.curves)  # two trials behind every point
    x, mean, se = run.curve("AL")
    assert x.tolist() == [0, 1, 2] and mean.shape == se.shape == (3,)
    # 2 trials × 2 strategies × iterations 0..2
    assert len(run.trials) == 12 and set(run.trials["strategy"].tolist()) == {"k=1", "AL"}
    assert run.trials["greedy_actions"].dtype.kind == "U" and len(run.trials["greedy_actions"][0]) == 12
    assert np.isnan(run.trials["chosen_k"][run.trials["iteration"] == 0]).all()


def test_a_preset_and_a_config_file_layer_as_on_the_cli(cli, tmp_path):
    file = tmp_path / "my.toml"
    file.write_text("gamma = 0.9\n")
    run = activepi.fig6(preset="arm-0.40", config=file, threads=1, **FIG6)
    out = cli_run(cli, tmp_path, "batting", "fig6", "--preset", "arm-0.40", "--config", str(file), *FIG6_FLAGS[:10])
    assert run.text["curves.csv"] == (out / "curves.csv").read_text()
    assert "height = 0.4" in run.config and "gamma = 0.9" in run.config


def test_keyword_tables_file_and_preset_each_replace_only_the_leaf_keys_they_name(tmp_path):
    import tomllib

    file = tmp_path / "ball.toml"
    file.write_text("[scene.ball]\nmass = 0.15\n")
    run = activepi.fig6(preset="arm-0.40", config=file, scene={"ball": {"radius": 0.05}}, threads=1, **FIG6)
    scene = tomllib.loads(run.config)["scene"]
    assert scene["arm"]["height"] == 0.4, "the preset's arm plane is kept"
    assert (scene["ball"]["mass"], scene["ball"]["radius"]) == (0.15, 0.05)
    assert scene["ball"]["distance"] == tomllib.loads(activepi.fig6(preset="arm-0.40", threads=1, **FIG6).config)["scene"]["ball"]["distance"]


def test_fig4_and_fig23_equal_the_cli(cli, tmp_path):
    run = activepi.fig4(trials=5, iterations=2, threads=2)
    out = cli_run(cli, tmp_path, "chain", "fig4", "--trials", "5", "--iterations", "2")
    assert run.text["curves.csv"] == (out / "curves.csv").read_text()
    run = activepi.fig23(trials=3, base_policies=["RRRRRLLLLL"])
    file = tmp_path / "fig23.toml"
    file.write_text('base_policies = ["RRRRRLLLLL"]\n')
    out = cli_run(cli, tmp_path / "b", "chain", "fig23", "--trials", "3", "--config", str(file))
    assert run.text["curves.csv"] == (out / "curves.csv").read_text()


def test_load_refuses_a_directory_that_holds_no_run(tmp_path):
    with pytest.raises(ValueError, match="manifest.json"):
        activepi.load(tmp_path)
    with pytest.raises(ValueError, match="dirs"):
        activepi.load()


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda: activepi.fig6(trials=0), ["trials", "0"]),
        (lambda: activepi.fig6(gama=0.9), ["gama", "gamma"]),
        (lambda: activepi.fig6(preset="nope"), ["nope", "paper"]),
        (lambda: activepi.fig6(set={"ball.distance": -1}, trials=1), ["ball.distance", "[0, 5] m"]),
        (lambda: activepi.fig6(set={"bogus": 1}, trials=1), ["bogus"]),
        (lambda: activepi.fig4(j_mode="sometimes"), ["j_mode", "sometimes"]),
        (lambda: activepi.fig4(config="/nonexistent.toml"), ["config", "/nonexistent.toml"]),
    ],
)
def test_bad_configurations_raise_value_errors_naming_the_key(call, words):
    with pytest.raises(ValueError) as e:
        call()
    assert all(w in str(e.value) for w in words), str(e.value)


def test_a_run_goes_into_pandas_in_long_format_and_file_by_file():
    pandas = pytest.importorskip("pandas")
    run = activepi.fig4(trials=3, iterations=2, threads=1)
    records = run.records()
    metrics = ["performance", "exact_performance", "scoring_episodes", "chosen_k", "J_1", "J_2", "rank", "nu", "ess",
               "reward_samples", "transitions", "physics_steps"]
    assert sorted({r["metric"] for r in records}) == sorted(metrics)
    assert len(records) == len(run.trials) * len(metrics)
    row = run.trials[(run.trials["strategy"] == "AL") & (run.trials["trial"] == 1) & (run.trials["iteration"] == 2)][0]
    assert {"strategy": "AL", "trial": 1, "iteration": 2, "metric": "exact_performance", "value": row["exact_performance"]} in records
    frame = run.to_frame()
    assert list(frame.columns) == ["strategy", "trial", "iteration", "metric", "value"]
    curves = pandas.DataFrame(run.files["curves.csv"])
    assert list(curves.columns) == list(run.curves.dtype.names) and len(curves) == len(run.curves)
    fig23 = activepi.fig23(trials=2, base_policies=["RRRRRLLLLL"])
    assert {"base_policy", "trial", "k", "metric", "value"} == set(fig23.records()[0])
    assert {r["metric"] for r in fig23.records()} == {"G", "J"}
