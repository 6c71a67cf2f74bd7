"""Looking at a run: NetCDF coordinates for xarray, compression, ParaView/CSV export, animations, info, figures.

Every check compares what a reader gets back with what the run wrote (exactly, or to the precision of the
format, stated per test), or asserts a property a user sees (one frame per record, the asked pixel size, labels
inside the figure); bad requests exit 2 with one line that says what is allowed.
"""

import xml.etree.ElementTree as ET

import netCDF4
import numpy as np
import pytest

from mpsflood import config
from mpsflood import kinds as K

from .helpers import CONFIGS
from .test_cli import mpsflood


@pytest.fixture(scope="module")
def sg07_nc(tmp_path_factory):
    """0.3 s of the paper's sg07 case (channel, bridge, four timbers), records every 0.1 s."""
    out = tmp_path_factory.mktemp("sg07") / "sg07.nc"
    r = mpsflood("run", str(CONFIGS / "sg07.toml"), "-o", str(out), "--set", "time.end=0.3")
    assert r.returncode == 0, r.stderr
    return out


def _nc(path, name, k=None):
    with netCDF4.Dataset(path) as ds:
        v = ds[name]
        return np.asarray(v[k] if k is not None else v[:])


# --- NetCDF for xarray and CF ---------------------------------------------------------------------------------
def test_xarray_indexes_depth_by_station_x(sg07_nc):
    xr = pytest.importorskip("xarray")
    with xr.open_dataset(sg07_nc) as ds:
        assert "x_station" in ds.coords and "x_station" in ds.indexes
        assert ds.x_station.attrs["units"] == "m" and ds.x_station.attrs["long_name"]
        for dim in ("time", "x_station", "timber", "particle"):
            assert dim in ds.indexes, dim
        h = ds.depth.sel(x_station=40.1, method="nearest")
        xs = _nc(sg07_nc, "x_station")
        j = int(np.argmin(np.abs(xs - 40.1)))
        assert float(h.x_station) == pytest.approx(xs[j])
        np.testing.assert_array_equal(h.values, _nc(sg07_nc, "depth")[:, j])
        # the approach flow is 1 m deep: the station nearest 40 m, under the deck's upstream edge, says so
        assert float(h.isel(time=0)) == pytest.approx(1.0, abs=0.05)
        np.testing.assert_array_equal(ds.particle.values, np.arange(ds.sizes["particle"]))
        np.testing.assert_array_equal(ds.timber.values, [1, 2, 3, 4])
        for name, var in ds.variables.items():
            assert "units" in var.attrs and "long_name" in var.attrs, name


def test_compression_round_trips_exactly_and_shrinks_the_file(tmp_path):
    """The same run written with and without output.compress: every particle value identical (zlib is
    lossless; the run is deterministic), the compressed file smaller."""
    sizes = {}
    for comp in ("false", "true"):
        out = tmp_path / f"c_{comp}.nc"
        r = mpsflood("run", str(CONFIGS / "hydrostatic.toml"), "-o", str(out), "--set", "time.end=0.1",
                     "--set", "time.output_interval=0.05", "--set", f"output.compress={comp}")
        assert r.returncode == 0, r.stderr
        sizes[comp] = out.stat().st_size
        with netCDF4.Dataset(out) as ds:
            assert ds["x"].filters()["zlib"] is (comp == "true")
    a, b = tmp_path / "c_false.nc", tmp_path / "c_true.nc"
    for name in ("x", "y", "u", "v", "p", "kind"):
        np.testing.assert_array_equal(_nc(a, name), _nc(b, name), err_msg=name)
    assert sizes["true"] < 0.9 * sizes["false"]
    xr = pytest.importorskip("xarray")  # a tank run is indexed by station x too
    with xr.open_dataset(b) as ds:
        xs = ds.x_station.values
        assert "x_station" in ds.indexes
        np.testing.assert_array_equal(ds.depth.sel(x_station=xs[-1] + 0.01, method="nearest").values,
                                      _nc(b, "depth")[:, -1])


def test_compress_level_out_of_range_is_a_config_error():
    with pytest.raises(config.ConfigError, match="output.complevel"):
        config.load(CONFIGS / "hydrostatic.toml", ["output.complevel=12"])


# --- ParaView and CSV export ------------------------------------------------------------------------------------
def _read_vtp(path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    r = vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    poly = r.GetOutput()
    pd = poly.GetPointData()
    arrays = {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)) for i in range(pd.GetNumberOfArrays())}
    return vtk_to_numpy(poly.GetPoints().GetData()), poly.GetNumberOfVerts(), arrays


def test_vtk_export_reads_back_with_vtk(sg07_nc, tmp_path):
    pytest.importorskip("vtkmodules")
    r = mpsflood("export", str(sg07_nc), "-o", str(tmp_path), "--every", "2")
    assert r.returncode == 0, r.stderr
    root = ET.parse(tmp_path / "sg07.pvd").getroot()
    sets = root.findall("./Collection/DataSet")
    times = _nc(sg07_nc, "time")
    assert [float(d.get("timestep")) for d in sets] == pytest.approx(list(times[::2]), abs=1e-12)
    body = _nc(sg07_nc, "body")
    for d, k in zip(sets, range(0, len(times), 2), strict=True):
        pts, nverts, arr = _read_vtp(tmp_path / d.get("file"))
        x, y, p = _nc(sg07_nc, "x", k), _nc(sg07_nc, "y", k), _nc(sg07_nc, "p", k)
        u, v, kind = _nc(sg07_nc, "u", k), _nc(sg07_nc, "v", k), _nc(sg07_nc, "kind", k)
        assert len(pts) == nverts == len(x)
        np.testing.assert_array_equal(pts[:, 0], x)  # float32 in the NetCDF file, exact in float64
        np.testing.assert_array_equal(pts[:, 1], y)
        np.testing.assert_array_equal(pts[:, 2], 0.0)
        np.testing.assert_array_equal(arr["pressure"], p)
        np.testing.assert_array_equal(arr["velocity"][:, :2], np.column_stack([u, v]))
        np.testing.assert_allclose(arr["speed"], np.hypot(u, v), rtol=1e-6)
        np.testing.assert_array_equal(arr["kind"], kind)
        np.testing.assert_array_equal(arr["body"], body)
        assert set(np.unique(arr["body"][arr["kind"] == K.TIMBER])) == {0, 1, 2, 3}  # the four timbers apart


def test_csv_export_matches_the_record(sg07_nc, tmp_path):
    r = mpsflood("export", str(sg07_nc), "-o", str(tmp_path), "--format", "csv", "--times", "0.2")
    assert r.returncode == 0, r.stderr
    files = sorted(tmp_path.glob("*.csv"))
    assert len(files) == 1
    with open(files[0]) as f:
        assert f.readline().startswith("# mpsflood record, t = 0.2 s")
        cols = f.readline().strip().split(",")
    data = np.loadtxt(files[0], delimiter=",", skiprows=2)
    k = int(np.argmin(np.abs(_nc(sg07_nc, "time") - 0.2)))
    assert cols[:2] == ["x_m", "y_m"] and data.shape == (len(_nc(sg07_nc, "x", k)), 8)
    # seven significant digits: float32 values come back to within one part in 10^6.5
    np.testing.assert_allclose(data[:, 0], _nc(sg07_nc, "x", k), rtol=5e-7, atol=1e-9)
    np.testing.assert_allclose(data[:, 5], _nc(sg07_nc, "p", k), rtol=5e-7, atol=1e-6)
    np.testing.assert_array_equal(data[:, 6], _nc(sg07_nc, "kind", k))


# --- animations ---------------------------------------------------------------------------------------------------
def test_gif_has_one_frame_per_chosen_record_and_the_asked_size(sg07_nc, tmp_path):
    from PIL import Image

    out = tmp_path / "a.gif"
    r = mpsflood("animate", str(sg07_nc), "-o", str(out), "--every", "2", "--size", "480x200",
                 "--color", "speed")
    assert r.returncode == 0, r.stderr
    n = len(_nc(sg07_nc, "time"))
    with Image.open(out) as im:
        assert im.size == (480, 200)
        assert im.n_frames == len(range(0, n, 2))


def test_mp4_has_one_frame_per_record_and_the_asked_size(sg07_nc, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "a.mp4"
    r = mpsflood("animate", str(sg07_nc), "-o", str(out), "--size", "320x160", "--color", "pressure",
                 "--window", "36,44")
    assert r.returncode == 0, r.stderr
    gen = imageio_ffmpeg.read_frames(str(out))
    meta = next(gen)
    assert tuple(meta["size"]) == (320, 160)
    assert sum(1 for _ in gen) == len(_nc(sg07_nc, "time"))


# --- bad input: exit 2 and one line saying what is allowed --------------------------------------------------------
def _not_a_run(tmp_path):
    path = tmp_path / "other.nc"
    with netCDF4.Dataset(path, "w") as ds:
        ds.createDimension("time", None)
        ds.createVariable("time", "f8", ("time",))[:] = [0.0, 1.0]
    return path


@pytest.mark.parametrize("args, says", [
    (["export", "{other}", "-o", "{tmp}/e"], "not an mpsflood run"),
    (["info", "{readme}"], "not a NetCDF file"),
    (["export", "{run}", "-o", "{tmp}/e", "--times", "9.5"], "allowed is 0 to 0.3 s"),
    (["animate", "{run}", "-o", "{tmp}/a.gif", "--color", "vorticity"], "allowed is one of kind, pressure, speed"),
    (["animate", "{run}", "-o", "{tmp}/a.avi"], "allowed output types are .gif, .mp4"),
    (["animate", "{run}", "-o", "{tmp}/a.mp4", "--size", "321x160"], "even width and height"),
    (["animate", "{run}", "-o", "{tmp}/a.gif", "--span", "0.2,5"], "allowed is 0 to 0.3 s"),
    (["animate", "{run}", "-o", "{tmp}/a.gif", "--view", "plan"], "allowed only for a 3-D run"),
    (["export", "{run}", "-o", "{tmp}/e", "--every", "0"], "integer >= 1"),
    (["plot", "{run}", "-o", "{tmp}/p", "--times", "0,100"], "--times 100: outside the run; allowed is 0 to 0.3 s"),
    (["plot", "{run}", "-o", "{tmp}/p", "--times", "abc"], "--times 'abc': allowed is comma-separated numbers"),
])
def test_bad_requests_exit_2_with_one_line(sg07_nc, tmp_path, args, says):
    from .helpers import ROOT

    fill = {"other": str(_not_a_run(tmp_path)), "run": str(sg07_nc), "tmp": str(tmp_path),
            "readme": str(ROOT / "README.md")}
    r = mpsflood(*[a.format(**fill) for a in args])
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert says in lines[0]


# --- info ------------------------------------------------------------------------------------------------------------
def test_info_counts_the_particles_by_kind(sg07_nc):
    r = mpsflood("info", str(sg07_nc))
    assert r.returncode == 0, r.stderr
    kind = _nc(sg07_nc, "kind", -1)
    last = next(line for line in r.stdout.splitlines() if "last" in line and "record" in line)
    for code, name in enumerate(K.NAMES):
        c = int(np.count_nonzero(kind == code))
        if c:
            assert f"{name} {c}" in last
    assert "status      completed" in r.stdout and "records     4, t = 0 to 0.3 s" in r.stdout
    assert "timbers     4" in r.stdout


# --- the figures: labels and tick labels inside the picture ------------------------------------------------------
def test_every_figure_has_labelled_axes_inside_the_figure(sg07_nc):
    import matplotlib

    matplotlib.use("Agg")
    from mpsflood.plotting.figures import figures

    seen = []
    for name, fig in figures(sg07_nc):
        seen.append(name)
        fig.set_dpi(150)  # as saved
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        box = fig.bbox
        for ax in fig.axes:
            if not ax.get_visible():
                continue
            assert ax.get_ylabel(), (name, "no y label")
            items = [ax.yaxis.label] + [t for t in ax.get_yticklabels() if t.get_text()]
            if ax.get_xlabel():
                items.append(ax.xaxis.label)
            for t in items:
                e = t.get_window_extent(renderer)
                # whole glyphs inside the picture, with at least 2 pixels to spare
                assert e.x0 >= box.x0 + 2 and e.x1 <= box.x1 - 2 and e.y0 >= box.y0 + 2, (name, t.get_text())
        assert any(ax.get_xlabel() for ax in fig.axes), name
        matplotlib.pyplot.close(fig)
    assert seen == ["snapshots", "depth_profiles", "timber_tracks"]


def test_a_round_timber_is_outlined_as_a_disk_of_its_diameter(tmp_path):
    """The animation's outline of a round timber: 24 corners at D / 2 from the recorded centroid (to 1e-12 m)."""
    from mpsflood.output.reader import Run

    from .test_geometry import TANK

    cfg = tmp_path / "round.toml"
    cfg.write_text(TANK.format(l0=0.04, end=0.1, h=0.8) + '[[scene.timbers]]\nshape = "round"\ndiameter = 0.4\n'
                   'x = 1.0\ny = 0.9\nspecific_gravity = 0.7\nu = 0.0\n')
    out = tmp_path / "round.nc"
    r = mpsflood("run", str(cfg), "-o", str(out))
    assert r.returncode == 0, r.stderr
    with Run(out) as run:
        poly = run.timber_outlines(run.n_records - 1)[0]
        cx, cy = (float(_nc(out, name, run.n_records - 1)[0]) for name in ("timber_x", "timber_y"))
    assert poly.shape == (24, 2)
    np.testing.assert_allclose(np.hypot(poly[:, 0] - cx, poly[:, 1] - cy), 0.2, atol=1e-12)
    r = mpsflood("animate", str(out), "-o", str(tmp_path / "r.gif"), "--size", "320x200")
    assert r.returncode == 0, r.stderr
