"""str() of a Python result is the table the CLI prints for the same inputs (its stdout
without the last newline, as print() adds it back): Robot.recover and Robot.inspect, planar
and spatial, with limits, several failed legs, free/broken joints and the statics
survey. Poses are given in degrees with degrees=True, the conversion the CLI does."""

import pathlib
import subprocess
import sys

import pytest

import parafault

REPO = pathlib.Path(__file__).resolve().parents[3]


def fmt(xs):
    return ",".join(str(x) for x in xs)


def stdout(cli_raw, *args):
    out = cli_raw(*args)
    assert out.returncode == 0, out.stderr
    assert out.stdout.endswith("\n")
    return out.stdout


RECOVER = [
    # (model, pose (deg), twist, CLI flags, Python fail dict, kwargs)
    # Table 1 case 1
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], ["--leg", "1", "--fail", "d=5"], {"1.d": 5.0}, {}),
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], ["--leg", "1", "--fail", "alpha=0", "--fail", "beta=jam"], {"1.alpha": 0, "1.beta": "jam"}, {}),
    # two failed legs: the platform verdict line
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], ["--fail", "1.d=5", "--fail", "2.beta=jam"], {"1.d": 5.0, "2.beta": "jam"}, {}),
    # only a free joint: no leg table, the platform section alone
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], ["--fail", "1.d=free"], {"1.d": "free"}, {}),
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], ["--leg", "1", "--fail", "d=5", "--weights", "1,2,3,4", "--lambda", "0.1,0,0,0.2"], {"1.d": 5.0}, {"weights": [1, 2, 3, 4], "lambda_": [0.1, 0, 0, 0.2]}),
    ("3rrr", [0.05, 0.02, 5], [0.1, 0.05, 0.2], ["--leg", "3", "--fail", "1=jam"], {"3.1": "jam"}, {}),
    # spatial, with U/S joint groups (the joint-parameter singularity lines)
    ("stewart-6ups", [0, 0, 1, 0, 0, 0], [0.1, 0, 0, 0, 0, 0.2], ["--leg", "1", "--fail", "1=jam"], {"1.1": "jam"}, {}),
    ("redundant-6pups", [0.05, 0, 1, 5, 0, 0], [0.1, 0, 0.05, 0, 0.1, 0], ["--leg", "4", "--fail", "2=0.3"], {"4.2": 0.3}, {}),
    ("stewart-6ups", [0, 0, 1, 0, 0, 0], [0.1, 0, 0, 0, 0, 0.2], ["--fail", "2.1=broken"], {"2.1": "broken"}, {}),
]


@pytest.mark.parametrize("model,pose,twist,flags,fail,kw", RECOVER)
def test_str_of_recover_is_the_cli_table(cli_raw, model, pose, twist, flags, fail, kw):
    want = stdout(cli_raw, "recover", model, "--pose", fmt(pose), "--twist", fmt(twist), *flags)
    r = parafault.load(model).recover(pose, twist, fail, degrees=True, **kw)
    assert str(r) + "\n" == want
    # repr stays one line, the notebook's summary
    assert "\n" not in repr(r)


def test_str_of_recover_within_limits_is_the_cli_table(cli_raw):
    want = stdout(
        cli_raw, "recover", "paper-3prpr", "--pose", "0,-1.5,-30", "--twist", "1,1,0",
        "--leg", "1", "--fail", "d=jam", "--limit", "l=0.8", "--limit", "alpha=-0.3:0.5",
    )
    r = parafault.load("paper-3prpr").recover(
        [0, -1.5, -30], [1, 1, 0], {"d": "jam"}, leg=1,
        limits={"l": 0.8, "alpha": (-0.3, 0.5)}, degrees=True,
    )
    assert "within joint velocity limits (sec. 3.1.3), leg 1" in want
    assert str(r) + "\n" == want


def cells(text):
    """{row label: cells} of a table: the label is the first 22 characters."""
    return {l[:22].strip(): l[22:].split() for l in text.splitlines() if len(l) > 22}


def test_readme_one_liner_prints_table_1_case_1(cli_raw):
    """The README's `python -c "... print(...recover(...))"` prints Table 1 case 1: the
    CLI's table for the same inputs, with the paper's values."""
    readme = (REPO / "README.md").read_text()
    line = next(l for l in readme.splitlines() if l.strip().startswith('python -c "import parafault; print('))
    code = line.strip()[len('python -c "'):-1]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    want = stdout(cli_raw, "recover", "paper-3prpr", "--pose", "1,0.5,-30", "--twist", "1,2,0.873", "--leg", "1", "--fail", "d=5")
    assert out.stdout == want
    # Table 1 case 1 of the paper (three decimals)
    c = cells(out.stdout)
    assert c["V_f (eq. 4)"] == ["5.086", "2.000", "0.873"]
    assert c["dq_corr (eq. 9/13)"] == ["0.000", "0.707", "-3.305", "-0.707"]
    assert c["dV_r (eq. 11)"] == ["0.000", "0.000", "0.000"]
    assert "verdict: full recovery" in out.stdout


INSPECT = [
    # (model, pose (deg), twist or None, failures, extra CLI flags, Python kwargs)
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], 2, [], {}),
    ("paper-3prpr", [0, -1.5, -30], None, 1, [], {}),
    ("3rrr", [0.05, 0.02, 10], None, 2, [], {}),
    ("paper-fig2c", [0, 0, 0], None, 1, ["--modes", "jam,free,broken"], {"modes": ("jam", "free", "broken")}),
    ("stewart-6ups", [0, 0, 1, 0, 0, 0], [0.1, 0, 0, 0, 0, 0.2], 2, [], {}),
    ("redundant-6pups", [0.05, 0, 1, 5, 0, 0], None, 1, [], {}),
    ("stewart-6ups", [0, 0, 1, 0, 0, 0], None, 0, [], {}),
]


@pytest.mark.parametrize("model,pose,twist,k,flags,kw", INSPECT)
def test_str_of_inspect_is_the_cli_table(cli_raw, model, pose, twist, k, flags, kw):
    args = ["inspect", model, "--pose", fmt(pose), "--failures", str(k), *flags]
    if twist is not None:
        args += ["--twist", fmt(twist)]
    want = stdout(cli_raw, *args)
    i = parafault.load(model).inspect(pose, twist, k, degrees=True, **kw)
    assert str(i) + "\n" == want
    assert "\n" not in repr(i)


@pytest.mark.parametrize("model,pose,wrench", [
    ("paper-fig2c", [0.3, -0.2, -30], [3, -2, 0.5]),
    ("cable-4", [0.2, 0.1, 0], [0, 9.81, 0]),
    ("cable-8", [0, 0, 1.5, 0, 0, 0], [0, 0, 98.1, 0, 0, 0]),
])
def test_str_of_inspect_with_a_wrench_is_the_cli_table(cli_raw, model, pose, wrench):
    want = stdout(
        cli_raw, "inspect", model, "--pose", fmt(pose), "--failures", "1", "--wrench", fmt(wrench)
    )
    got = parafault.load(model).inspect(pose, None, 1, wrench=wrench, degrees=True)
    assert "statics, W = [" in want
    assert str(got) + "\n" == want


STATICS = [
    # (model, pose (deg), wrench, CLI flags, Python kwargs)
    ("paper-3rpr", [0, 0, -30], [10, -5, 1], ["--fail", "1.l=free"], {"fail": {"1.l": "free"}}),
    ("paper-3rpr", [0, 0, -30], [10, -5, 1], ["--effort-limit", "2.l=-3:3"], {"effort_limits": {"2.l": (-3.0, 3.0)}}),
    ("cable-4", [0.2, 0.1, 0], [0, 9.81, 0], [], {}),
    ("cable-4", [0.2, 0.1, 0], [0, 9.81, 0], ["--fail", "3.l=broken"], {"fail": {"3.l": "broken"}}),
    ("cable-4", [0.2, 0.1, 0], [0, 9.81, 0], ["--wrench-box", "1,1,0.1"], {"wrench_box": [1, 1, 0.1]}),
    ("stewart-6ups", [0, 0, 1, 0, 0, 0], [0, 0, 100, 0, 0, 0], ["--fail", "1.l=jam"], {"fail": {"1.l": "jam"}}),
]


@pytest.mark.parametrize("model,pose,wrench,flags,kw", STATICS)
def test_str_of_statics_is_the_cli_table(cli_raw, model, pose, wrench, flags, kw):
    want = stdout(cli_raw, "statics", model, "--pose", fmt(pose), "--wrench", fmt(wrench), *flags)
    got = parafault.load(model).statics(pose, wrench, degrees=True, **kw)
    assert str(got) + "\n" == want
    # still the dict of statics --json: repr, equality, pickling and copies as a dict
    assert isinstance(got, dict)
    assert repr(got) == repr(dict(got))
    import copy
    import pickle

    back = pickle.loads(pickle.dumps(got))
    assert type(back) is dict and back == got
    assert copy.deepcopy(got) == got
