"""The replay's poses through the C CasADi generates from the pose function (what a wheel's
install without CasADi evaluates) equal CasADi's own; the report's CSV reader without pyarrow
reads what pyarrow's does."""
import sys

import numpy as np
import pytest

from cosim.columns import COLUMNS
from cosim.fmubuild.host_libraries import compile_library
from cosim.fmubuild.platforms import HOST
from cosim.parameters import parameter_vector
from cosim.report import replay_library
from cosim.report.folder_data import read_series
from cosim.report.kinematics import as_poses, casadi_poses, pose_function


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    folder = tmp_path_factory.mktemp("replay")
    source = replay_library.generate_c(pose_function(), folder)
    return compile_library(replay_library.STEM, [source], [], folder, platforms=[HOST], generated=True)[HOST.folder]


@pytest.mark.parametrize("n, changes", [(1, {}), (replay_library.CHUNK + 3, {}), (40, {"alpha_T": [0.3], "l": [0.45]})])
def test_the_generated_c_gives_casadi_s_poses(library, n, changes):
    """n samples across a padded last chunk, and other parameters than the default."""
    q = np.random.default_rng(n).uniform(-1.5, 1.5, size=(n, 9))
    p = np.asarray(parameter_vector(**changes)).ravel()
    got, want = as_poses(n, *replay_library.evaluate(library, q, p)), casadi_poses(q, p)
    for key in want:
        assert got[key].shape == want[key].shape
        assert np.abs(got[key] - want[key]).max() < 1e-14, key


def test_the_csv_is_read_alike_with_and_without_pyarrow(tmp_path, monkeypatch):
    pytest.importorskip("pyarrow")
    data = np.random.default_rng(3).normal(size=(7, len(COLUMNS)))
    path = tmp_path / "timeseries.csv"
    path.write_text("# diverged: at 0.1 s\n" + ",".join(COLUMNS) + "\n"
                    + "".join(",".join(repr(float(x)) for x in row) + "\n" for row in data))
    with_pyarrow = read_series(path)
    monkeypatch.setitem(sys.modules, "pyarrow", None)          # import pyarrow now raises ImportError
    without = read_series(path)
    assert np.array_equal(np.isnan(with_pyarrow), np.isnan(without))
    assert np.array_equal(np.nan_to_num(with_pyarrow), np.nan_to_num(without))
    assert not np.isnan(without[:, 0]).any()
