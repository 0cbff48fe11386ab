"""activeforce.read_trajectory: the GSD and LAMMPS fixtures read back equal to the same
poses given as CSV, and a box that differs from the file's is a ValueError."""

from pathlib import Path

import numpy as np
import pytest

import activeforce as af

FIXTURES = Path(__file__).resolve().parents[2] / "data" / "fixtures"


def sort(t):
    order = np.lexsort((t["id"], t["step"]))
    return {k: v[order] for k, v in t.items()}


@pytest.mark.parametrize("native, csv", [("small.gsd", "small_gsd.csv"), ("small.lammpstrj", "small_lammps.csv")])
def test_formats_read_the_same_poses_as_csv(native, csv):
    a = sort(af.read_trajectory(FIXTURES / native, 10.0))
    b = sort(af.read_trajectory(FIXTURES / csv, 10.0))
    assert a["step"].dtype == np.uint64 and a["id"].dtype == np.uint32
    for key in ("step", "id", "x", "y"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    # theta from atan2 in two maths libraries: equal to a few ulp.
    np.testing.assert_allclose(a["theta"], b["theta"], rtol=0, atol=1e-14)


def test_lammps_forces_become_labels():
    t = af.read_trajectory(FIXTURES / "small.lammpstrj", 10.0)
    assert np.isfinite(t["f_x"]).all() and np.isfinite(t["f_y"]).all()
    assert np.isnan(af.read_trajectory(FIXTURES / "small_gsd.csv", 10.0)["f_x"]).all()


def test_a_box_other_than_the_files_is_a_value_error():
    with pytest.raises(ValueError, match="small.gsd"):
        af.read_trajectory(FIXTURES / "small.gsd", 12.0)
