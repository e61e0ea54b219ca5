"""uam-cosim export-crosscheck: a folder in the FMI Cross-Check layout that FMPy's own
validator of vendor repositories accepts, whose references FMPy reproduces from the inputs."""
from pathlib import Path

import pytest

from cosim import __version__
from cosim.cli import EXIT_BAD_INPUT, EXIT_OK, main
from cosim.exports.crosscheck import STEP, host_platform

from cosim.laws.registry import NAMES  # noqa: E402

MODELS = tuple(sorted(("plant", "mission", *NAMES)))   # every registered law's FMU


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("xc") / "crosscheck"
    assert main(["export-crosscheck", str(out)]) == EXIT_OK
    return out


CASES = [("cs", m) for m in MODELS] + [("me", "plant")]     # the plant as Model Exchange too


# win64's references come from replaying FMPy's calls on the win64 DLL under wine (.ci/run
# installs both); co-simulation only.
WIN64 = [("cs", m, "win64") for m in MODELS]


def model_dir(out, model, interface="cs", platform=None):
    return out / "fmus" / "2.0" / interface / (platform or host_platform()) / "uam-cosim" / __version__ / model


def test_layout_has_every_model_under_the_host_platform_and_win64(exported):
    assert sorted(p.name for p in (exported / "fmus" / "2.0").iterdir()) == ["cs", "me"]
    assert sorted(p.name for p in (exported / "fmus" / "2.0" / "cs").iterdir()) == sorted([host_platform(), "win64"])
    assert [p.name for p in (exported / "fmus" / "2.0" / "me").iterdir()] == [host_platform()]
    assert [p.name for p in model_dir(exported, "", "me").iterdir()] == ["plant"]
    for interface, model, *platform in CASES + WIN64:
        files = sorted(p.name for p in model_dir(exported, model, interface, *platform).iterdir())
        expected = {f"{model}.fmu", f"{model}_ref.csv", f"{model}_ref.opt", "README.md"}
        if model != "mission":           # the mission FMU has no inputs
            expected.add(f"{model}_in.csv")
        assert files == sorted(expected), model
    readme = (exported / "README.md").read_text()
    assert f"results for **{host_platform()}, win64**" in readme and "aarch64-linux" in readme


def test_fmpy_validate_vendor_repo_reports_no_problem(exported):
    from fmpy.cross_check.validate_vendor_repo import validate_repo
    fmu_count, result_count, problems = validate_repo(str(exported))
    assert (fmu_count, result_count, problems) == (len(CASES) + len(WIN64), 0, [])


def test_fmpy_validator_sees_a_broken_option_file(exported, tmp_path):
    """The check above looks at these files: a copy with a StopTime before StartTime fails it."""
    import shutil
    from fmpy.cross_check.validate_vendor_repo import validate_repo
    copy = tmp_path / "copy"
    shutil.copytree(exported, copy)
    opt = model_dir(copy, "plant") / "plant_ref.opt"
    opt.write_text(opt.read_text().replace("StopTime, 2.0", "StopTime, -1.0"))
    _, _, problems = validate_repo(str(copy))
    assert len(problems) == 1 and "plant_ref.opt" in problems[0]


@pytest.mark.filterwarnings("ignore:Please import:DeprecationWarning")   # FMPy's scipy.ndimage.filters
@pytest.mark.parametrize("interface, model", CASES)
def test_an_importer_reproduces_the_reference_from_the_inputs(exported, interface, model):
    """What an importing tool does: simulate MODEL.fmu as MODEL_ref.opt says, with MODEL_in.csv,
    and compare with MODEL_ref.csv by FMPy's cross-check criterion; here bit for bit too."""
    import fmpy
    import numpy as np
    from fmpy.cross_check import validate_result
    from fmpy.util import read_csv, read_ref_opt_file
    folder = model_dir(exported, model, interface)
    opt = read_ref_opt_file(str(folder / f"{model}_ref.opt"))
    assert opt["StepSize"] == STEP
    ref = read_csv(folder / f"{model}_ref.csv")
    inputs = folder / f"{model}_in.csv"
    how = {"fmi_type": "ModelExchange", "solver": "CVode", "relative_tolerance": opt["RelTol"]} \
        if interface == "me" else {"step_size": opt["StepSize"]}
    result = fmpy.simulate_fmu(str(folder / f"{model}.fmu"), stop_time=opt["StopTime"], **how,
                               output_interval=opt["OutputIntervalLength"], output=list(ref.dtype.names[1:]),
                               input=read_csv(inputs) if inputs.exists() else None)
    assert validate_result(result, ref, opt["StartTime"], opt["StopTime"]) is None
    for name in ref.dtype.names:
        np.testing.assert_array_equal(result[name], ref[name], err_msg=name)
    assert np.ptp([ref[n] for n in ref.dtype.names[1:]], axis=1).max() > 0     # something moves


def test_the_model_exchange_reference_is_the_co_simulation_one_within_cvodes_tolerance(exported):
    """Two integrators of the same equations: CVODE at rtol 1e-6 against RK4 at 1 ms; measured
    3e-5 at most (q[9], a joint angle), so 1e-4 of each output's range holds with room."""
    import numpy as np
    from fmpy.util import read_csv
    me = read_csv(model_dir(exported, "plant", "me") / "plant_ref.csv")
    cs = read_csv(model_dir(exported, "plant") / "plant_ref.csv")
    for name in cs.dtype.names[1:]:
        on_cs_times = np.interp(cs["time"], me["time"], me[name])    # ME has a row before and after the step
        assert np.abs(on_cs_times - cs[name]).max() < 1e-4 * max(np.ptp(cs[name]), 1.0), name


@pytest.mark.parametrize("model", MODELS)
def test_the_win64_binary_computes_what_the_host_binary_computes(exported, model):
    """The replay made FMPy's calls on the win64 DLL: the same rows at the same times, and
    values within the platforms' tolerance (docs/platforms.md#platform-tolerance: win64 stays
    within 3e-12 of linux64 over 3 s of the closed loop; 1e-10 of each output's range here)."""
    import numpy as np
    from fmpy.util import read_csv
    win = read_csv(model_dir(exported, model, platform="win64") / f"{model}_ref.csv")
    host = read_csv(model_dir(exported, model) / f"{model}_ref.csv")
    assert win.dtype.names == host.dtype.names
    np.testing.assert_array_equal(win["time"], host["time"])
    for name in host.dtype.names[1:]:
        assert np.abs(win[name] - host[name]).max() <= 1e-10 * max(np.ptp(host[name]), 1.0), name
    readme = (model_dir(exported, model, platform="win64") / "README.md").read_text()
    assert "win64 binary under wine" in readme


def test_without_wine_the_folder_says_why_win64_is_missing(tmp_path, monkeypatch):
    import shutil as shutil_module
    from cosim.exports import crosscheck_replay
    real = shutil_module.which
    monkeypatch.setattr(crosscheck_replay.shutil, "which", lambda name: None if "wine" in name else real(name))
    monkeypatch.setattr(crosscheck_replay, "WINE_LOADER", tmp_path / "no-wine")
    out = tmp_path / "xc"
    assert main(["export-crosscheck", str(out)]) == EXIT_OK
    assert [p.name for p in (out / "fmus" / "2.0" / "cs").iterdir()] == [host_platform()]
    assert "No win64 references: replaying FMPy's calls on the win64 binary needs wine64 (apt-get install wine64)" \
        in (out / "README.md").read_text()


def test_an_existing_out_is_never_overwritten(tmp_path, capsys):
    out = tmp_path / "taken"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    assert main(["export-crosscheck", str(out)]) == EXIT_BAD_INPUT
    assert "already exists" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["mine.txt"]


@pytest.mark.parametrize("theirs", ["folder", "symlink"])
def test_a_wine_prefix_the_cross_check_did_not_make_is_refused_and_left_alone(tmp_path, monkeypatch, theirs):
    """UAM_COSIM_BUILD_DIR pointing at a folder whose wine-prefix is the user's own (or links to
    it): refused as bad input before anything is simulated; wine never runs on it."""
    from cosim.exports import crosscheck_replay
    from cosim.api.errors import bad_input_errors
    home, users = tmp_path / "home", tmp_path / "users-prefix"
    home.mkdir()
    users.mkdir()
    (users / "system.reg").write_text("the user's registry")
    if theirs == "folder":
        (home / "wine-prefix").mkdir()
        (home / "wine-prefix" / "system.reg").write_text("the user's registry")
    else:
        (home / "wine-prefix").symlink_to(users)
    monkeypatch.setenv("UAM_COSIM_BUILD_DIR", str(home))
    monkeypatch.setattr(crosscheck_replay, "record", lambda *a: pytest.fail("simulated before the refusal"))
    with pytest.raises(bad_input_errors(), match="is not the wine prefix a cross-check made"):
        crosscheck_replay.win64_results(None, [("plant.fmu", None)])
    assert sorted(p.name for p in (home / "wine-prefix").iterdir()) == ["system.reg"]
    assert sorted(p.name for p in users.iterdir()) == ["system.reg"]


def test_the_cross_check_s_own_wine_prefix_is_made_marked_and_reused(tmp_path, monkeypatch):
    from cosim.exports import crosscheck_replay
    monkeypatch.setenv("UAM_COSIM_BUILD_DIR", str(tmp_path / "home"))
    prefix = crosscheck_replay.our_wine_prefix()
    assert prefix == tmp_path / "home" / "wine-prefix"
    assert [p.name for p in prefix.iterdir()] == [crosscheck_replay.WINE_PREFIX_MARK]
    (prefix / "system.reg").write_text("wine's, made by the first replay")
    assert crosscheck_replay.our_wine_prefix() == prefix
