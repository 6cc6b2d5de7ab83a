"""`campaign`: the records and Table II equal `wristpass campaign`'s, in process, on a ProcessPoolExecutor and
on a real two-process Dask cluster, whatever the chunking; bad options name the keyword."""

import csv
from concurrent.futures import Executor, Future, ProcessPoolExecutor

import numpy as np
import pytest

import wristpass as wp
from wristpass import _native

from conftest import SUBSET, assert_same_records, csv_columns


@pytest.fixture(scope="module")
def in_process():
    return wp.campaign(**SUBSET)


def test_in_process_records_equal_the_cli(cli_campaign, in_process):
    rows, table2 = cli_campaign
    want = csv_columns(rows)
    assert list(in_process.records) == list(_native.RECORD_COLUMNS) == list(rows[0].keys())
    assert len(in_process.records["id"]) == len(rows) == 2 * 6 * 2
    assert_same_records(in_process.records, want)
    assert in_process.table2 == table2
    assert in_process.timing["trajectories"] == 12


def test_table2_and_rates(in_process):
    t = in_process.table2
    assert [(c["offset_mm"], c["speed"]) for c in t["cells"]] == [(0.0, 0.4), (5.0, 0.4)]
    assert "paper" in in_process.table2_text and "bypass" in in_process.baselines_markdown
    rates = in_process.rates()
    assert list(rates) == ["offset_mm", "speed", "paper", "bypass", "paper_ntp", "paper_otp"]
    r = in_process.records
    for i, d in enumerate((0.0, 5.0)):
        paper = (r["method"] == "paper") & (r["offset_mm"] == d)
        assert rates["paper"][i] == pytest.approx(100.0 * r["success"][paper].mean())
    assert rates["paper_ntp"][0] == 92.3  # the paper's published Table II cell at d = 0, 0.4 m/s


def test_process_pool_in_chunks_equals_in_process(in_process):
    with ProcessPoolExecutor(max_workers=2) as pool:
        chunked = wp.campaign(**SUBSET, executor=pool, chunk_size=5)
    assert_same_records(chunked.records, in_process.records)
    assert chunked.table2 == in_process.table2
    assert chunked.table2_text == in_process.table2_text and chunked.timing is None


def test_dask_local_cluster_equals_the_cli(cli_campaign):
    distributed = pytest.importorskip("distributed")
    rows, table2 = cli_campaign
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        result = wp.campaign(**SUBSET, executor=client, chunk_size=4)
    assert_same_records(result.records, csv_columns(rows))
    assert result.table2 == table2


def test_plan_rows_round_trip_and_chunks_are_independent(in_process):
    options = wp._campaign._options(**SUBSET)
    rows, workspace, lines_run = _native.campaign_plan(options)
    assert rows.shape == (12, _native.TRAJECTORY_ROW_WIDTH)
    assert lines_run == [(0.0, 6), (5.0, 6)]
    # Any single trajectory alone gives its records of the whole run.
    one = wp.run_chunk(options, rows[7:8])
    ids = list(in_process.records["id"])
    first = ids.index(one["id"][0])
    for name, col in one.items():
        whole = in_process.records[name][first : first + 2]
        assert list(col) == list(whole) or np.array_equal(col, whole, equal_nan=True), name


class InlineExecutor(Executor):
    """The smallest Executor: runs each task at submission."""

    def __init__(self):
        self.tasks = 0

    def submit(self, fn, /, *args, **kwargs):
        self.tasks += 1
        future = Future()
        future.set_result(fn(*args, **kwargs))
        return future


class FailFirstExecutor(Executor):
    """Its first task fails; the others stay pending, as on a busy cluster."""

    def __init__(self):
        self.futures = []

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        if not self.futures:
            future.set_exception(RuntimeError("worker lost"))
        self.futures.append(future)
        return future


def test_a_failed_chunk_cancels_the_chunks_not_started():
    ex = FailFirstExecutor()
    with pytest.raises(RuntimeError, match="worker lost"):
        wp.campaign(**SUBSET, executor=ex, chunk_size=3)
    assert len(ex.futures) == 4
    assert all(f.cancelled() for f in ex.futures[1:])


def test_any_executor_and_column_types(in_process):
    ex = InlineExecutor()
    result = wp.campaign(**SUBSET, executor=ex, chunk_size=12)
    assert ex.tasks == 1
    assert_same_records(result.records, in_process.records)
    r = result.records
    assert r["pose"].dtype == np.int64 and r["success"].dtype == bool and r["theta"].dtype == np.float64
    assert r["predicted_manageable"].dtype == np.int8 and set(r["predicted_manageable"]) <= {-1, 0, 1}
    assert r["id"].dtype.kind == "U" and (r["failure"][r["success"]] == "").all()


def test_search_orders_equal_the_cli_and_keep_the_verdicts(cli, tmp_path):
    """`search_order` and `least_deviation` reach the look-ahead as the CLI's flags do: the records equal
    `wristpass campaign --search-order paper`'s, and the verdicts do not depend on the order."""
    subset = dict(SUBSET, methods=["paper", "predictive"], offsets_mm=[0, 10], limit_lines=8)
    flags = ["--poses", "9", "--offsets-mm", "0,10", "--speeds", "0.4", "--limit-lines", "8",
             "--methods", "paper,predictive", "--prediction"]
    out = tmp_path / "paper-first"
    cli("campaign", "--out", str(out), "-q", *flags, "--search-order", "paper")
    with open(out / "records.csv", newline="") as f:
        want = csv_columns(list(csv.DictReader(f)))
    paper_first = wp.campaign(**subset, search_order="paper")
    assert_same_records(paper_first.records, want)
    predictive = paper_first.records["method"] == "predictive"
    for other in (wp.campaign(**subset), wp.campaign(**subset, search_order="nominal", least_deviation=True)):
        assert list(other.records["success"][predictive]) == list(paper_first.records["success"][predictive])
    # The order changes what is simulated on these lines, not only the verdicts' bookkeeping.
    default = wp.campaign(**subset)
    assert list(default.records["lookahead_samples"][predictive]) != list(
        paper_first.records["lookahead_samples"][predictive]
    )


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(speeds=[0.4, 0.0]), r"^speeds: 0(\.0)? must be > 0"),
        (dict(speeds=[99.0]), r"^speeds: 99 m/s must lie in"),
        (dict(offsets_mm=[-1]), r"^offsets_mm: -1 must lie in \[0, 1000\] mm"),
        (dict(poses=[13]), r"^poses: pose 13 is not in 1..=12"),
        (dict(methods=["paper", "magic"]), r"^methods: unknown method `magic`"),
        (dict(robot="nope"), r"^robot: unknown robot `nope`"),
        (dict(limit_lines=0), r"^limit_lines: 0 is not a line count"),
        (dict(samples_per_cycle=0), r"^samples_per_cycle: 0 would never finish"),
        (dict(lookahead_samples=0), r"^lookahead_samples: 0 would check nothing"),
        (dict(threads=0), r"^threads: 0 is not a thread count"),
        (dict(half_length=-1.0), r"^half_length: -1 must lie in \(0, 5\] m"),
        (dict(gamma=float("nan")), r"^gamma: NaN rad must lie in"),
        (dict(limit_lines=-3), r"^limit_lines: expected an int >= 0"),
        (dict(threads=1.5), r"^threads: expected an int >= 0"),
        (dict(chunk_size=0), r"^chunk_size: expected an int >= 1"),
        (dict(search_order="candidates"), r"^search_order: unknown order `candidates`"),
        (dict(least_deviation="yes"), r"^least_deviation: "),
        (dict(ceiling="no"), r"^ceiling: "),
        (dict(poses=[1.7]), r"^poses: expected pose indices \(ints\), got \[1.7\]"),
        (dict(poses=[True]), r"^poses: expected pose indices"),
        (dict(half_length="x"), r"^half_length: expected a number, got 'x'"),
        (dict(speeds=True), r"^speeds: expected a number or a list of numbers, got True"),
        (dict(speeds=["fast"]), r"^speeds: expected a number or a list of numbers"),
        (dict(speeds=["0.4"]), r"^speeds: expected a number or a list of numbers, got \['0.4'\]"),
        (dict(offsets_mm=[10**400]), r"^offsets_mm: a number does not fit in a float64"),
        (dict(half_length=10**400), r"^half_length: a number does not fit in a float64"),
        (dict(samples_per_cycle=2**64), r"^samples_per_cycle: expected an int >= 0 and <= 1000000000, got 18446744073709551616$"),
        (dict(limit_lines=2**64), r"^limit_lines: expected an int >= 0 and <= 9223372036854775807, got 18446744073709551616$"),
        (dict(methods=[1, 2]), r"^methods: expected method names \(str\), got \[1, 2\]"),
        (dict(methods=5), r"^methods: expected method names \(str\), got 5"),
        # A value of the user's is never rewritten as a keyword.
        (dict(methods=["paper", "--magic"]), r"^methods: unknown method `--magic`"),
        (dict(chunk_size=np.int64(0)), r"^chunk_size: expected an int >= 1, got 0"),
    ],
)
def test_bad_options_name_the_keyword(kwargs, message):
    with pytest.raises(ValueError, match=message):
        wp.campaign(**kwargs)


def test_bad_rows_and_columns_are_value_errors():
    options = wp._campaign._options(**SUBSET)
    with pytest.raises(ValueError, match=r"rows: expected 38 columns"):
        wp.run_chunk(options, np.zeros((2, 5)))
    with pytest.raises(ValueError, match=r"rows\[0, 0\]: nan is not finite|rows\[0, 0\]: NaN is not finite"):
        wp.run_chunk(options, np.full((1, _native.TRAJECTORY_ROW_WIDTH), np.nan))
    rows = _native.campaign_plan(options)[0]
    slow = rows[:1].copy()
    slow[0, 37] = 1e-300
    with pytest.raises(ValueError, match=r"rows\[0, 37\]: speed 1e-300 m/s must lie in"):
        wp.run_chunk(options, slow)
    far = rows[:1].copy()
    far[0, 9] = 1e6
    with pytest.raises(ValueError, match=r"rows\[0\]: the line is longer than 10 m"):
        wp.run_chunk(options, far)
    with pytest.raises(ValueError, match=r"unknown option `colour`"):
        _native.campaign_plan(dict(options, colour="red"))
    with pytest.raises(ValueError, match=r"the column `id` is missing"):
        _native.campaign_table(options, {}, [], [], 0)


def test_a_numpy_chunk_size_is_a_count_and_a_non_executor_is_refused():
    ex = InlineExecutor()
    result = wp.campaign(**SUBSET, executor=ex, chunk_size=np.int64(5))
    assert ex.tasks == 3 and len(result.records["id"]) == 24
    with pytest.raises(TypeError, match=r"^executor: expected None or a concurrent.futures.Executor .*got 'dask'"):
        wp.campaign(**SUBSET, executor="dask")


def test_run_chunk_refuses_complex_and_non_numeric_rows():
    options = wp._campaign._options(**SUBSET)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's ComplexWarning would otherwise be the only sign
        with pytest.raises(ValueError, match=r"^rows: expected real numbers, got a complex array"):
            wp.run_chunk(options, np.zeros((0, _native.TRAJECTORY_ROW_WIDTH), complex))
    with pytest.raises(ValueError, match=r"^rows: expected an array of numbers, got dtype <U1"):
        wp.run_chunk(options, np.full((1, _native.TRAJECTORY_ROW_WIDTH), "1"))


#: Two speeds: in process, a line's detection is shared by its speeds (`Runner::run_line`); in a chunk each
#: trajectory runs alone.
TWO_SPEEDS = dict(poses=[9], offsets_mm=[5], speeds=[0.1, 0.4], limit_lines=3, methods=["paper", "bypass"],
                  prediction=True)


def test_executor_equals_in_process_at_two_speeds():
    whole = wp.campaign(**TWO_SPEEDS)
    assert sorted(set(whole.records["speed"])) == [0.1, 0.4]
    for chunk_size in (1, 4):
        chunked = wp.campaign(**TWO_SPEEDS, executor=InlineExecutor(), chunk_size=chunk_size)
        assert_same_records(chunked.records, whole.records)
        assert chunked.table2 == whole.table2


def test_zero_d_arrays_are_numbers_in_the_lists():
    from wristpass._campaign import _options

    assert _options(speeds=[np.array(0.1), np.array(0.4)])["speeds"] == _options(speeds=[0.1, 0.4])["speeds"]
    assert _options(offsets_mm=np.array(5.0))["offsets_mm"] == _options(offsets_mm=[5])["offsets_mm"]
    with pytest.raises(ValueError, match="^speeds:"):
        _options(speeds=[np.array([0.1, 0.2])])
