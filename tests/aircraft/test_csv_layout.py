"""The CSV layout: export and import agree; inputs from elsewhere need only the core columns."""

import pytest

from aircraft.csv_layout import REQUIRED_COLUMNS, read_csv, unit_warnings, write_csv
from aircraft.errors import RecordingError
from aircraft.flight_model import InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.sample import SAMPLE_FIELDS, FlightPhase

IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=1.4655,
                      alt_agl=300.0, airspeed=50.0, ground=False)


def _samples(n=120):
    model = MockFlightModel(MotionScript.sine(1, 0.5, 1.0, rotational=True))
    out = [model.start(IC)]
    out += [model.step(model.trim_controls()) for _ in range(n - 1)]
    return out


def test_round_trip_is_exact(tmp_path):
    samples = _samples()
    assert write_csv(samples, tmp_path / "out.csv") == len(samples)
    assert read_csv(tmp_path / "out.csv") == samples


def test_header_is_the_documented_layout(tmp_path):
    write_csv(_samples(2), tmp_path / "out.csv")
    header = (tmp_path / "out.csv").read_text().splitlines()[0]
    assert header.split(",") == list(SAMPLE_FIELDS)
    assert header.startswith("t,fx,fy,fz,p,q,r,")


def test_minimal_columns_from_another_simulator(tmp_path):
    """Only the required columns: accelerations differentiated, nz from fz, phase cruise."""
    rows = [",".join(REQUIRED_COLUMNS)]
    for k in range(5):
        rows.append(f"{k / 60},0.1,0,-9.81,0,{0.01 * k},0,0,0.05,1.5")
    path = tmp_path / "in.csv"
    path.write_text("\n".join(rows) + "\n")
    samples = read_csv(path)
    assert len(samples) == 5
    assert samples[2].qdot == pytest.approx(0.6)
    assert samples[0].nz == pytest.approx(9.81 / 9.80665)
    assert samples[0].phase is FlightPhase.CRUISE and samples[0].wow is False


@pytest.mark.parametrize("text, message", [
    ("t,fx\n0,1\n", r"in.csv:1: missing column\(s\): fy, fz"),
    ("t,fx,fy,fz,p,q,r,phi,theta,psi,speed\n", r"in.csv:1: unknown column\(s\): speed"),
    ("t,fx,fy,fz,p,q,r,phi,theta,psi\n0,0,0,-9.8,0,0,0,0,0,0\n0.1,0,x,-9.8,0,0,0,0,0,0\n",
     r"in.csv:3: fy: not a number: 'x'"),
    ("t,fx,fy,fz,p,q,r,phi,theta,psi\n0,0,0,nan,0,0,0,0,0,0\n", r"in.csv:2: fz: not a finite number"),
    ("t,fx,fy,fz,p,q,r,phi,theta,psi\n0,0,0,-9.8,0,0,0,0,0,0\n0,0,0,-9.8,0,0,0,0,0,0\n",
     r"in.csv:3: t: time does not increase"),
    ("t,fx,fy,fz,p,q,r,phi,theta,psi\n0,0,0,-9.8,0,0\n", r"in.csv:2: 6 values, expected 10"),
    ("", r"in.csv: empty file"),
])
def test_bad_csv_names_line_and_column(tmp_path, text, message):
    path = tmp_path / "in.csv"
    path.write_text(text)
    with pytest.raises(RecordingError, match=message):
        read_csv(path)


def _minimal(rows):
    return ",".join(REQUIRED_COLUMNS) + "\n" + "\n".join(rows) + "\n"


@pytest.mark.parametrize("content, message", [
    ("t,fx,fy,fz,p,q,r,phi,theta,psi,fx\n0,0,0,-9.8,0,0,0,0,0,0,0\n".encode(),
     "in.csv:1: repeated column(s): fx"),
    ("t,fx,fy,fz,p,q,r,phi,theta,psi\n0,0,0,-9.8,0,0,0,0,0,0 \u00b0\n".encode("latin-1"),
     "not UTF-8 text"),
    (_minimal(["0,0,0,-9.8,0,0,0,0,0," + "1" * (128 * 1024 + 1)]).encode(),
     "in.csv:2: field larger than field limit"),
])
def test_undecodable_csv_is_a_one_line_error(tmp_path, content, message):
    """Repeated columns, bytes that are not UTF-8, a field over the csv module's limit."""
    path = tmp_path / "in.csv"
    path.write_bytes(content)
    with pytest.raises(RecordingError) as error:
        read_csv(path)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_units_that_look_wrong_are_warned_about(tmp_path):
    """t in ms and forces in g are read (values are values) but each gives one warning."""
    right = [f"{k / 60},0.1,0,-9.81,0,0,0,0,0.05,1.5" for k in range(30)]
    in_ms_and_g = [f"{k * 1000 / 60},0.01,0,-1.0,0,0,0,0,0.05,1.5" for k in range(30)]
    for rows, expected in ((right, []), (in_ms_and_g, ["t: median frame step 16.7 s",
                                                       "fx, fy, fz: median |f| 1"])):
        path = tmp_path / "in.csv"
        path.write_text(_minimal(rows))
        found = unit_warnings(read_csv(path))
        assert len(found) == len(expected)
        assert all(line.startswith(start) for line, start in zip(found, expected, strict=True))
