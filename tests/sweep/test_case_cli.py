"""The single-case command: JSON record, series file, refused inputs."""
import json

import numpy as np
import pytest
import xarray as xr

from kernel import ModelParams, refine
from sweep_helpers import cli

REQUIRED = ("D_b", "D_t", "v_in", "R_D", "status", "group", "n_contacts", "contacts", "t_c",
            "v_out", "dp_norm", "F_max", "alpha_max", "M_max", "M_Elast", "M_Rupt", "zone",
            "w_mid_max", "energy_residual", "dt", "N", "steps", "wall_time")


def test_json_record_has_every_field_and_option():
    p = cli(["case", "--D_b", "0.575", "--D_t", "0.75", "--v_in", "5", "--json",
             "--set", "N=41", "contact_memory=keep"])
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    for key in REQUIRED:
        assert key in d, key
    assert d["options"]["N"] == 41 and d["options"]["contact_memory"] == "keep"
    from sweep.options import all_option_specs
    assert set(d["options"]) == set(all_option_specs())
    assert d["R_D"] == pytest.approx(0.575 / 0.75)
    assert d["n_contacts"] == len(d["contacts"]) >= 1
    for c in d["contacts"]:
        assert {"start", "end", "impulse", "F_peak"} <= set(c)
        assert c["end"] > c["start"] >= 0 and c["impulse"] > 0 and c["F_peak"] > 0
    assert d["dp_norm"] == pytest.approx((5 - d["v_out"]) / 5)
    assert d["group"] in ("A", "B", "C", None) and d["zone"] in (1, 2, 3)


def test_summary_is_readable_text():
    p = cli(["case", "--D_b", "0.915", "--D_t", "0.575", "--v_in", "5"])
    assert p.returncode == 0, p.stderr
    assert "dp_norm" in p.stdout and "m/s" in p.stdout and "contact 2:" in p.stdout


def test_series_file_has_units_and_long_names(tmp_path):
    f = tmp_path / "s.nc"
    p = cli(["case", "--D_b", "0.575", "--D_t", "0.75", "--v_in", "5", "--series", str(f),
             "--series-dt", "2e-4"])
    assert p.returncode == 0, p.stderr
    with xr.open_dataset(f, decode_times=False) as ds:   # time: nominal-epoch seconds
        for name in ("F", "alpha", "y_b", "v_b", "w_mid", "v_mid", "W_Ext", "W_bend",
                     "W_shear", "W_Cont", "dE_k_stem", "W_Damp", "residual"):
            assert name in ds, name
        for name, var in ds.variables.items():
            assert var.attrs.get("units") and var.attrs.get("long_name"), name
        t = ds["time"].values
        # sampled every whole number of steps near 2e-4 s: the fine chain's, then (once the
        # block has left for good) the free stem's coarser chain's, one gap between
        dt = np.diff(t)
        assert np.all(dt > 0.5 * 2e-4) and np.all(dt < 2 * 2e-4)
        assert len(np.unique(np.round(dt / dt[0], 9))) <= 3
        # the contact force is positive only where alpha > 0
        assert np.all(ds["F"].values[ds["alpha"].values <= 0] == 0)
        assert ds.attrs["option_N"] == ModelParams().N and ds.attrs["status"] == "ok"
        assert ds.attrs["option_symmetry"] == "auto" and ds.attrs["chain"] == "half"
        assert ds.attrs["N"] in refine.levels(ModelParams())     # the run the series is of


@pytest.mark.parametrize("args, fragment", [
    (["--D_b", "-0.5"], "D_b=-0.5"),
    (["--D_b", "0"], "D_b=0.0"),
    (["--D_t", "nan"], "D_t=nan"),
    (["--v_in", "inf"], "v_in=inf"),
    (["--v_in", "fast"], "'fast' is not a number"),
    (["--set", "colour=red"], "unknown option 'colour'"),
    (["--set", "N=80"], "N=80"),
    (["--set", "E_NL=1e11"], "E_NL"),
    (["--set", "sigma_Rupt=1e6"], "sigma_Rupt"),
    (["--set", "nu=0.6"], "nu=0.6"),
    (["--set", "nu_2=-1"], "nu_2=-1.0"),
    (["--D_b", "1.24", "--D_t", "0.2"], "max_R_D"),
    (["--series-dt", "0"], "--series-dt"),
    (["--set", "supports=glued"], "one of pinned, spring, cable"),
    (["--set", "k_support=1e6"], "not used with supports=pinned"),
    (["--set", "supports=spring", "--set", "k_support=-1"], "k_support=-1.0"),
    (["--set", "supports=cable", "--set", "k_support=1e6", "--set", "s_support=-0.1"],
     "s_support=-0.1"),
])
def test_bad_input_one_line_exit_2(args, fragment):
    base = {"--D_b": "0.575", "--D_t": "0.75", "--v_in": "5"}
    argv = ["case"]
    given = dict(zip(args[::2], args[1::2]))
    for k, v in base.items():
        argv += [k, given.pop(k, v)]
    for k, v in given.items():
        argv += [k, v]
    p = cli(argv)
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    lines = [x for x in p.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and fragment in lines[0], p.stderr
    assert "Traceback" not in p.stderr


def test_ratio_limit_can_be_lifted():
    p = cli(["case", "--D_b", "1.24", "--D_t", "0.2", "--v_in", "5", "--set", "max_R_D=7",
             "--json"])
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["R_D"] == pytest.approx(6.2)
