"""Config validation: every malformed config fails with one line naming the key."""

import json
import os
import socket
import subprocess
import sys
import textwrap

import pytest
import yaml
from hypothesis import example, given, settings
from hypothesis import strategies as st

from jaxrl_hrc.core.schema import ConfigError
from jaxrl_hrc.engine.config import apply_overrides, load_config, parse_config

GOOD = {
    "experiment": "t",
    "env": {"name": "MountainCar3D", "params": {"max_steps": 300}},
    "variants": [{"name": "r", "algo": "random", "static": {"total_steps": 100, "steps_per_update": 10}}],
    "sweep": {"seeds": 2},
    "run": {"chunks": 2},
}


def test_good_config_fills_defaults():
    cfg = parse_config(GOOD)
    v = cfg.variants[0]
    assert v.static == {"total_steps": 100, "steps_per_update": 10, "max_episodes": 1000}
    assert v.env_params == {"max_steps": 300}
    assert cfg.seeds == 2 and cfg.run["chunks"] == 2 and cfg.mode == "cartesian"


def _with(path, value):
    raw = yaml.safe_load(yaml.safe_dump(GOOD))
    node = raw
    parts = path.split(".")
    for p in parts[:-1]:
        node = node[int(p)] if p.isdigit() else node[p]
    node[int(parts[-1]) if parts[-1].isdigit() else parts[-1]] = value
    return raw


@pytest.mark.parametrize(
    "path,value,expect",
    [
        ("bogus", 1, "bogus: unknown key; allowed: description, env, experiment, kind, run, sweep, variants"),
        ("env.name", "Nope", "env.name: unknown env 'Nope'; allowed: "),
        ("env.params.max_steps", "many", "env.params.max_steps: expected int, got 'many'"),
        ("env.params.wheels", 4, "env.params.wheels: unknown param of env 'MountainCar3D'; allowed: force, "),
        ("env.params", {"\n": 1}, "env.params.'\\n': unknown param of env 'MountainCar3D'; allowed: "),
        (
            "env.static",
            {"bogus": 1},
            "env.static.bogus: unknown option of env 'MountainCar3D'; allowed: n_axes, push, walls",
        ),
        ("env.static", {3: 1}, "env.static.3: unknown option of env 'MountainCar3D'; allowed: "),
        ("env", {"name": "MountainCar3D", "a b": 1}, "env.'a b': unknown key; allowed: name, params, static"),
        ("env", {"name": "MountainCar3D", None: 1}, "env.None: unknown key; allowed: name, params, static"),
        ("sweep.axes", {"env.x\ny": [1]}, "sweep.axes.'env.x\\ny': variant 'r' has no env 'x\\ny'"),
        ("variants.0.algo", "sac", "variants.0.algo: unknown algorithm 'sac'; allowed: "),
        ("variants.0.static.total_steps", -5, "variants.0.static.total_steps: expected int in [1, inf], got -5"),
        ("variants.0.static.total_steps", "ten", "variants.0.static.total_steps: expected int in [1, inf], got 'ten'"),
        (
            "variants.0.static.typo",
            1,
            "variants.0.static.typo: unknown key of algorithm 'random'; allowed: max_episodes, steps_per_update, "
            "total_steps",
        ),
        ("sweep.seeds", 0, "sweep.seeds: expected int in [1, 10000000], got 0"),
        ("sweep.seeds", 2.5, "sweep.seeds: expected int in [1, 10000000], got 2.5"),
        ("sweep.mode", "grid", "sweep.mode: expected one of 'cartesian', 'zip', got 'grid'"),
        ("sweep.axes", {"hparams.alpha": [0.1]}, "sweep.axes.hparams.alpha: variant 'r' has no hparams 'alpha'"),
        ("sweep.axes", {"alpha": [0.1]}, "sweep.axes.alpha: axis must be 'hparams.<name>' or 'env.<param>'"),
        ("sweep.axes", {"env.force": []}, "sweep.axes.env.force: expected a non-empty list of numbers"),
        ("sweep.axes", {"env.force": ["x"]}, "sweep.axes.env.force: expected list of float"),
        ("run.chunks", True, "run.chunks: expected int in [1, 100000], got True"),
        ("variants", [], "variants: expected a non-empty list of variants"),
        ("experiment", 3, "experiment: expected str, got 3"),
    ],
)
def test_error_messages_name_key_and_allowed(path, value, expect):
    with pytest.raises(ConfigError) as err:
        parse_config(_with(path, value))
    assert str(err.value).startswith(expect), str(err.value)
    assert "\n" not in str(err.value)


def test_zip_axes_need_equal_lengths_and_ranges_expand():
    raw = _with("sweep.axes", {"env.force": [0.001, 0.002], "env.gravity": [0.0025]})
    raw["sweep"]["mode"] = "zip"
    with pytest.raises(ConfigError, match="mode 'zip' needs axes of equal length"):
        parse_config(raw)
    cfg = parse_config(_with("sweep.axes", {"env.force": {"start": 0.001, "stop": 0.002, "num": 3}}))
    assert cfg.axes["env.force"] == pytest.approx([0.001, 0.0015, 0.002])


def test_file_errors(tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(ConfigError, match="config: file is empty"):
        load_config(empty)
    bad = tmp_path / "bad.yaml"
    bad.write_text("experiment: [unclosed\n")
    with pytest.raises(ConfigError, match="config: cannot parse YAML at line"):
        load_config(bad)
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="expected a mapping at the top level"):
        load_config(lst)
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "missing.yaml")


def test_overrides():
    raw = apply_overrides(GOOD, ["sweep.seeds=5", "static.total_steps=40", "variants.0.name=x"])
    cfg = parse_config(raw)
    assert cfg.seeds == 5 and cfg.variants[0].static["total_steps"] == 40 and cfg.variants[0].name == "x"
    with pytest.raises(ConfigError, match="expected key=value"):
        apply_overrides(GOOD, ["sweep.seeds"])
    with pytest.raises(ConfigError, match="no list index '3'"):
        apply_overrides(GOOD, ["variants.3.name=y"])


_scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-(10**12), 10**12), st.floats(allow_nan=True), st.text(max_size=8)
)
_values = st.recursive(
    _scalars,
    lambda c: st.one_of(st.lists(c, max_size=3), st.dictionaries(st.text(max_size=6), c, max_size=3)),
    max_leaves=8,
)
_keys = st.sampled_from(
    [
        "experiment",
        "env",
        "env.name",
        "env.params",
        "env.params.max_steps",
        "env.static",
        "variants",
        "variants.0",
        "variants.0.algo",
        "variants.0.static",
        "variants.0.static.total_steps",
        "variants.0.hparams",
        "sweep",
        "sweep.seeds",
        "sweep.axes",
        "sweep.mode",
        "run",
        "run.chunks",
        "junk",
    ]
)


def prop_malformed_config_gives_one_line(edits):
    """Any edit of a good config either validates or fails with one non-empty line."""
    raw = yaml.safe_load(yaml.safe_dump(GOOD))
    for path, value in edits:
        node, parts = raw, path.split(".")
        try:
            for p in parts[:-1]:
                node = node[int(p)] if p.isdigit() else node[p]
            node[int(parts[-1]) if parts[-1].isdigit() else parts[-1]] = value
        except (KeyError, IndexError, TypeError, ValueError):
            continue
    try:
        parse_config(raw)
    except ConfigError as err:
        assert _one_line(str(err)), str(err)


_edits = st.lists(st.tuples(_keys, _values), min_size=1, max_size=3)


@settings(max_examples=250)
@given(_edits)
@example([("env", {"\n": None})])  # a key with a newline once gave a two-line message
@example([("env.params", {"\r": 0})])
@example([("variants.0.static", {"\x85": 0})])  # NEL: str.splitlines() breaks there too
@example([("sweep.axes", {"env.\u2028": [1.0]})])
def test_random_malformed_configs_never_traceback(edits):
    prop_malformed_config_gives_one_line(edits)


def _one_line(msg: str) -> bool:
    return bool(msg) and len(msg.splitlines()) == 1


_override_keys = st.one_of(
    st.sampled_from(["sweep.seeds", "static.total_steps", "hparams.alpha", "variants.0.name", "env.params.max_steps"]),
    st.lists(
        st.one_of(st.sampled_from(["variants", "0", "7", "env", "static", "sweep"]), st.text(max_size=4)),
        min_size=1,
        max_size=4,
    ).map(".".join),
)
_override_values = st.one_of(
    st.integers(-5, 10**6).map(str), st.text(max_size=8), st.sampled_from(["[1, 2", "{a: 1}", "~", "'x"])
)


def prop_overrides_apply_or_fail_in_one_line(key, text, sep):
    """``--set`` never raises anything but a one-line ConfigError, and a set value is read back."""
    item = f"{key}{sep}{text}"
    try:
        raw = apply_overrides(GOOD, [item])
    except ConfigError as err:
        assert _one_line(str(err)), str(err)
        return
    assert "=" in item and raw is not GOOD
    key, _, text = item.partition("=")  # the first "=" ends the key (a key may not hold one)
    value = yaml.safe_load(text)
    parts = key.strip().split(".")
    nodes = raw["variants"] if parts[0] in ("hparams", "static") else [raw]
    for node in nodes:
        for p in parts[:-1]:
            node = node[int(p)] if isinstance(node, list) else node[p]
        assert node[int(parts[-1]) if isinstance(node, list) else parts[-1]] == value
    assert GOOD["sweep"] == {"seeds": 2}  # the input is not changed


_override_args = (_override_keys, _override_values, st.sampled_from(["=", "", ":"]))


@settings(max_examples=200)
@given(*_override_args)
@example("variants.\u00b2.name", "x", "=")  # a non-ASCII digit once reached int()
@example("sweep..seeds", "1", "=")
@example("sweep.seeds.deeper", "1", "=")  # through a scalar
@example(" sweep.seeds ", "3", "=")
@example("variants.0=", "0", "=")  # the first "=" ends the key
@example("sweep.seeds", "=", "")
def test_set_overrides_property(key, text, sep):
    prop_overrides_apply_or_fail_in_one_line(key, text, sep)


@pytest.mark.slow
def test_config_properties_deep():
    """The config and --set properties with fresh random seeds and many more examples (slow tier)."""
    deep = settings(derandomize=False, max_examples=2000, database=None, deadline=None)
    deep(given(_edits)(prop_malformed_config_gives_one_line))()
    deep(given(*_override_args)(prop_overrides_apply_or_fail_in_one_line))()


def test_env_options_name_the_env_and_list_its_options():
    import envs_mjx
    from envs_mjx.registry import EnvOptionError

    with pytest.raises(
        EnvOptionError, match=r"^env 'MountainCar3D': unknown option: 'bogus'; options: n_axes, push, walls$"
    ):
        envs_mjx.make("MountainCar3D", bogus=1)
    with pytest.raises(EnvOptionError, match=r"^env 'Swimmer': unknown option: 'links'; options: n_links, obs, "):
        envs_mjx.make("Swimmer", links=3)
    # a constructor forwarding **static: checked by the signature of what it calls
    with pytest.raises(EnvOptionError, match=r"^env 'Swimmer3': unknown option: 'bogus'; options: .*n_substeps"):
        envs_mjx.make("Swimmer3", bogus=1)
    with pytest.raises(EnvOptionError, match=r"^env 'Swimmer3': option fixed by this env: 'n_links'; options: obs,"):
        envs_mjx.make("Swimmer3", n_links=4)
    assert isinstance(EnvOptionError("e", "k", None), TypeError)  # callers catching TypeError still do


def test_python_api_errors_are_one_line():
    import jaxrl_hrc

    cases = [
        (("qlearning", "MountainCar3D", {"bogus": 1}), "static.bogus: unknown key of algorithm 'qlearning'; allowed: "),
        (("qlearning", "MountainCar3D", {"\n": 1}), "static.'\\n': unknown key of algorithm 'qlearning'"),
        (("qlearning", "MountainCar3D", [1]), "static: expected a mapping of 'qlearning' options, got [1]"),
        (("sac", "MountainCar3D"), "algo: unknown algorithm 'sac'; allowed: "),
        (("qlearning", "Pong"), "env: unknown env 'Pong'; allowed: "),
    ]
    for args, expect in cases:
        with pytest.raises(ConfigError) as err:
            jaxrl_hrc.make_train(*args)
        assert str(err.value).startswith(expect) and _one_line(str(err.value)), str(err.value)
    train = jaxrl_hrc.make_train("random", "MountainCar3D", {"total_steps": 100})
    with pytest.raises(ConfigError, match=r"^hparams.'a\\nb': unknown key of algorithm 'random'; allowed: $"):
        train(None, {"a\nb": 1.0})


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "jaxrl_hrc.engine.cli", *args], capture_output=True, text=True, cwd=cwd
    )


def _main(capsys, *args):
    """``jaxrl-hrc ARGS`` in this process: (exit status, stdout, stderr)."""
    from jaxrl_hrc.engine.cli import main

    try:
        code = main(list(args))
    except SystemExit as exit_:  # argparse
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_errors_exit_2_with_one_line(tmp_path, capsys):
    from jaxrl_hrc.engine.store.lock import LOCK_NAME

    cases = {
        "empty.yaml": "",
        "junk.yaml": ":::\n  - [",
        "key.yaml": yaml.safe_dump(_with("variants.0.static.total_steps", -1)),
        "env.yaml": yaml.safe_dump(_with("env.name", "Pong")),
        "newline.yaml": yaml.safe_dump(_with("env", {"name": "MountainCar3D", "\n": 1})),
    }
    for name, text in cases.items():
        (tmp_path / name).write_text(text)
    runs = [["run", str(tmp_path / name), "--out", str(tmp_path / "o")] for name in cases]
    good = str(tmp_path / "good.yaml")
    (tmp_path / "good.yaml").write_text(yaml.safe_dump(GOOD))
    (tmp_path / "locked").mkdir()
    (tmp_path / "locked" / LOCK_NAME).write_text(json.dumps({"host": socket.gethostname(), "pid": os.getpid()}))
    (tmp_path / "bad_summary").mkdir()
    (tmp_path / "bad_summary" / "summary.json").write_text("{")
    runs += [
        ["run", good, "--set", "sweep..seeds=1"],
        ["run", good, "--set", "sweep.seeds=[1"],
        ["run", good, "--variant", "zz"],
        ["run", good, "--out", str(tmp_path / "locked")],
        ["run", good, "--bogus-flag"],
        ["nosuchcommand"],
        ["summary", str(tmp_path / "bad_summary")],  # an unexpected error: one line too
    ]
    for argv in runs:
        code, _, err = _main(capsys, *argv)
        assert code == 2, (argv, err)
        assert err.startswith("jaxrl-hrc: error: ") and len(err.strip().splitlines()) == 1, (argv, err)
    _, _, err = _main(capsys, "run", good, "--out", str(tmp_path / "locked"))
    assert f"another run is writing this folder (host {socket.gethostname()!r}, pid {os.getpid()}" in err
    _, _, err = _main(capsys, "summary", str(tmp_path / "bad_summary"))
    assert "JSONDecodeError" in err and "--debug" in err


def test_cli_debug_shows_the_traceback(tmp_path, capsys):
    (tmp_path / "summary.json").write_text("{")
    with pytest.raises(json.JSONDecodeError):
        _main(capsys, "summary", str(tmp_path), "--debug")
    res = _cli("run", str(tmp_path / "missing.yaml"), "--debug")  # the installed entry point, with --debug
    assert res.returncode == 1 and "Traceback" in res.stderr and "ConfigError: config: no such file" in res.stderr


def test_cli_run_list_summary_plot(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        textwrap.dedent("""
        experiment: smoke
        env: {name: MountainCar2D}
        variants:
          - {name: random, algo: random, static: {total_steps: 600, steps_per_update: 200, max_episodes: 8}}
        sweep: {seeds: 2}
        run: {chunks: 3}
    """)
    )
    out = tmp_path / "out"
    code, stdout, err = _main(capsys, "run", str(cfg), "--out", str(out), "--quiet", "--set", "sweep.seeds=3")
    assert code == 0, err
    assert "random" in stdout and (out / "summary.json").exists()
    summary = yaml.safe_load((out / "summary.json").read_text())
    assert summary["runs"][0]["n_seeds"] == 3
    assert summary["runs"][0]["final_return_mean"] == -200.0  # random never reaches the goal in 200 steps
    code, stdout, _ = _main(capsys, "summary", str(out))
    assert code == 0 and "smoke" in stdout
    code, stdout, _ = _main(capsys, "plot", str(out))
    assert code == 0 and "learning_curve.png" in stdout
    code, stdout, _ = _main(capsys, "list")
    assert code == 0 and "MountainCar3D" in stdout and "random" in stdout
    code, _, err = _main(capsys, "summary", str(tmp_path))
    assert code == 2 and "no summary.json" in err


def test_select_variants():
    from jaxrl_hrc.engine.config import select_variants

    raw = yaml.safe_load(yaml.safe_dump(GOOD))
    raw["variants"].append(dict(raw["variants"][0], name="r2"))
    cfg = parse_config(raw)
    assert [v.name for v in select_variants(cfg, ["r2"]).variants] == ["r2"]
    with pytest.raises(ConfigError, match="--variant 'zz': no such variant; allowed: r, r2"):
        select_variants(cfg, ["zz"])


def test_property_tests_draw_the_same_examples_every_run():
    """The default Hypothesis profile (tests/conftest.py) is derandomized and keeps no database,
    so the fast tier passes or fails on the code alone."""
    if os.environ.get("HYPOTHESIS_PROFILE", "repro") != "repro":
        pytest.skip("another Hypothesis profile was chosen")
    assert settings.default.derandomize is True and settings.default.database is None
