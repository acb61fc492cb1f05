import numpy as np
import pytest

from kinetime.errors import TrajectoryError
from kinetime.method.trajectory import Trajectory, read_trajectory, write_trajectory


def write(tmp_path, text, name="traj.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def grid_csv(n=20, dt=0.01, extra_row=None):
    rows = ["t,x,z"] + [f"{k * dt:.6f},{np.sin(k / 3):.9f},{k * 0.1:.3f}" for k in range(n)]
    if extra_row:
        rows.append(extra_row)
    return "\n".join(rows) + "\n"


def test_reads_and_round_trips(tmp_path):
    traj = read_trajectory(write(tmp_path, grid_csv()))
    assert traj.names == ("x", "z") and traj.n_samples == 20
    assert traj.dt == pytest.approx(0.01, rel=1e-9)
    assert traj.period == pytest.approx(0.2)
    out = tmp_path / "out.csv"
    write_trajectory(out, traj)
    again = read_trajectory(out)
    assert np.allclose(again.values, traj.values, atol=1e-11)
    with pytest.raises(ValueError):
        traj.values[0, 0] = 1.0  # read-only


def test_a_last_row_repeating_the_first_is_dropped(tmp_path):
    text = grid_csv(extra_row=f"{20 * 0.01:.6f},{np.sin(0):.9f},0.000")
    assert read_trajectory(write(tmp_path, text)).n_samples == 20


def test_a_dwell_across_the_cycles_end_keeps_its_last_row(tmp_path):
    """A cycle that starts and ends standing still: its last rows equal the first, and the last
    is a sample of the cycle (P_M = n t_M), not a repeated start."""
    n, dt = 400, 0.01
    k = np.arange(n)
    x = np.where((k > 40) & (k < 360), np.sin(np.pi * (k - 40) / 320) ** 2, 0.0)
    rows = ["t,x"] + [f"{i * dt:.6f},{v:.9f}" for i, v in zip(k, x, strict=True)]
    traj = read_trajectory(write(tmp_path, "\n".join(rows)))
    assert traj.n_samples == n
    assert traj.period == pytest.approx(n * dt)


def test_rounded_times_are_accepted_within_the_stated_tolerance(tmp_path):
    rows = ["t,x"] + [f"{k * 3.75 / 4097:.6f},{np.sin(k / 100):.6f}" for k in range(4097)]
    traj = read_trajectory(write(tmp_path, "\n".join(rows)))
    assert traj.dt == pytest.approx(3.75 / 4097, rel=1e-7)


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "empty"),
        ("x,z\n1,2\n", "first column is 'x'"),
        ("t\n0\n0.1\n", "only the 't' column"),
        ("t,x,x\n" + "\n".join(f"{k},{k},{k}" for k in range(20)), "appears twice"),
        (grid_csv().replace("0.010000,0.327194697", "0.010000,inf", 1), "not finite"),
        (grid_csv().replace("0.050000", "0.057000", 1), "not uniformly spaced"),
        (grid_csv(n=5), "expected at least 16"),
        (grid_csv().replace("0.020000,", "0.020000,abc,", 1), "line 4"),
    ],
)
def test_bad_csv(tmp_path, text, message):
    with pytest.raises(TrajectoryError, match=message):
        read_trajectory(write(tmp_path, text))


def test_nan_is_named(tmp_path):
    text = grid_csv().splitlines()
    parts = text[3].split(",")
    parts[1] = "nan"
    text[3] = ",".join(parts)
    with pytest.raises(TrajectoryError, match="line 4, column 2: 'nan' is not finite"):
        read_trajectory(write(tmp_path, "\n".join(text)))


def test_shape_is_checked():
    with pytest.raises(TrajectoryError):
        Trajectory(0.1, ("x",), np.zeros((5, 2)))


def test_the_csv_text_is_numpys_savetxt_text():
    """The writer formats each row at once; the text is savetxt's, digit for digit."""
    import io

    from kinetime.method.trajectory import Trajectory, format_csv

    rng = np.random.default_rng(3)
    values = rng.normal(size=(50, 3)) * 10.0 ** rng.integers(-8, 8, (50, 3))
    values[0] = [0.0, -0.0, 1e-320]
    traj = Trajectory(0.004, ("x", "z", "pitch"), values)
    out = io.StringIO()
    out.write("t,x,z,pitch\n")
    np.savetxt(out, np.column_stack([traj.times, values]), delimiter=",", fmt="%.17g")
    assert format_csv(traj) == out.getvalue()
