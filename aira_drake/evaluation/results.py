"""The results file of a batch run (a sweep, a paper experiment): one CSV row per
finished episode, appended at once.

Crash safety rests on three rules. A row is one ``write`` of one line ending in a
newline, followed by flush and fsync, so a row is either complete on disk or is an
unterminated tail. Only newline-terminated lines count as rows; an unterminated tail
(a kill during the write) is ignored by readers and cut off, and only it, before the
next append. Rows are never rewritten or reordered, so a finished episode is never lost.
A lock (``flock``) keeps two runs from appending to the same file at once. A file that
is neither empty nor begun by a results header (another program's file, another
version's sweep) is refused, and neither cut nor appended to.

Columns (COLUMNS): the episode key, its parameters, and the EpisodeResult fields
(aira_drake.evaluation.episode); lists are JSON strings, a missing value (no touchdown: no landing
error) is an empty field. :func:`load_results` turns rows back into typed dicts.
"""

import csv
import io
import json
import os
from pathlib import Path

try:
    import fcntl
except ImportError:  # not POSIX: no lock, the rest works
    fcntl = None

# Parameters of the episode (what the sweep chose), then what the episode measured.
PARAMETER_COLUMNS = (
    # the episode's stable identity in its sweep (aira_drake.evaluation.sweep_spec)
    "key",
    "scene",  # scene file name
    # the paper source of the scene's landing light (aira_drake.scene.light_sources);
    # "" = the scene's own emitters
    "light_source",
    "rig", "vehicle",
    "start_name",  # the scene's named start, "" for a start given as coordinates
    "start_x_m", "start_y_m", "start_z_m", "start_yaw_deg",
    "replicate",  # 0 .. seeds-1 at one grid point
    "seed",  # the episode's seed (derived from the sweep seed and the parameters, or given)
    "duration_s", "reflection_bounces",
)
RESULT_COLUMNS = (
    "outcome", "landing_error_m", "landing_time_s", "sim_time_s", "wall_time_s",
    "setup_time_s", "final_x_m", "final_y_m", "final_z_m",
    "crash_point_m",  # JSON [x, y, z] or empty
    "los_jumps",  # how many line-of-sight jumps guidance detected
    "los_jumps_s",  # JSON list of their times
    "phases",  # JSON [[t, phase], ...]
)
COLUMNS = PARAMETER_COLUMNS + RESULT_COLUMNS
HEADER_LINE = ",".join(COLUMNS) + "\n"

INT_COLUMNS = frozenset({"replicate", "seed", "reflection_bounces", "los_jumps"})
FLOAT_COLUMNS = frozenset({
    "start_x_m", "start_y_m", "start_z_m", "start_yaw_deg", "duration_s",
    "landing_error_m", "landing_time_s", "sim_time_s", "wall_time_s", "setup_time_s",
    "final_x_m", "final_y_m", "final_z_m"})
JSON_COLUMNS = frozenset({"crash_point_m", "los_jumps_s", "phases"})


class ResultsFileError(ValueError):
    """A results file that cannot be read or appended to (not a results file, another
    version's columns, locked)."""


def result_columns(result: dict) -> dict:
    """The RESULT_COLUMNS of one EpisodeResult (as dataclasses.asdict gives it)."""
    final = result["final_position_m"]
    return {
        "outcome": result["outcome"],
        "landing_error_m": result["landing_error_m"],
        "landing_time_s": result["landing_time_s"],
        "sim_time_s": result["sim_time_s"],
        "wall_time_s": result["wall_time_s"],
        "setup_time_s": result["setup_time_s"],
        "final_x_m": final[0], "final_y_m": final[1], "final_z_m": final[2],
        "crash_point_m": result["crash_point_m"],
        "los_jumps": len(result["los_jumps_s"]),
        "los_jumps_s": result["los_jumps_s"],
        "phases": result["phases"],
    }


def _field_text(name: str, value) -> str:
    if value is None:
        return ""
    if name in JSON_COLUMNS:
        return json.dumps(value, separators=(",", ":"))
    if name in FLOAT_COLUMNS:
        return repr(float(value))  # repr round-trips a float exactly
    return str(value)


def _field_value(name: str, text: str):
    if name in INT_COLUMNS | FLOAT_COLUMNS | JSON_COLUMNS and text == "":
        return None
    if name in INT_COLUMNS:
        return int(text)
    if name in FLOAT_COLUMNS:
        return float(text)
    if name in JSON_COLUMNS:
        return json.loads(text)
    return text


def format_row(row: dict) -> str:
    """One CSV line (newline-terminated) holding exactly COLUMNS."""
    missing = set(COLUMNS) - set(row)
    if missing:
        raise ValueError(f"row lacks columns {sorted(missing)}")
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(
        [_field_text(name, row[name]) for name in COLUMNS])
    return buffer.getvalue()


def _complete_lines(text: str) -> list[str]:
    """The newline-terminated lines of `text`; an unterminated tail is dropped."""
    lines = text.split("\n")
    return lines[:-1]  # the part after the last newline is "" or a half-written row


def _parse_rows(path: Path) -> tuple[list[str] | None, list[dict]]:
    """(header or None, typed rows) of the complete lines; malformed lines skipped.
    ResultsFileError for a file that is not CSV text."""
    if not path.is_file():
        return None, []
    data = path.read_bytes()
    try:  # the complete lines only: a kill may have cut a character of the tail
        lines = _complete_lines(data[:data.rfind(b"\n") + 1].decode())
        if not lines:
            return None, []
        header = next(csv.reader([lines[0]]))
        rows = []
        for fields in csv.reader(lines[1:]):
            if len(fields) != len(header):
                continue
            try:
                rows.append({n: _field_value(n, t) for n, t in zip(header, fields)})
            except (ValueError, json.JSONDecodeError):
                continue
    except UnicodeDecodeError:
        raise ResultsFileError(f"{path}: {_NOT_RESULTS} (not UTF-8 text); write to a new "
                               "file") from None
    except csv.Error as e:
        raise ResultsFileError(f"{path}: {_NOT_RESULTS} (not CSV: {e}); write to a new "
                               "file") from None
    return header, rows


_NOT_RESULTS = "not a sweep's results file, left as it is"


def _check_is_results_file(path: Path, header: list[str] | None) -> None:
    """ResultsFileError unless `path` is empty, a results file of this version, or a
    half-written header line (a kill during the first write)."""
    if header is None:
        foreign = path.is_file() and not HEADER_LINE.encode().startswith(path.read_bytes())
    else:
        foreign = not header or header[0] != COLUMNS[0]
    if foreign:
        raise ResultsFileError(f"{path}: {_NOT_RESULTS} (its first line is not the "
                               f"header '{COLUMNS[0]},{COLUMNS[1]},...'); write to a new file")
    if header is not None and tuple(header) != COLUMNS:
        raise ResultsFileError(
            f"{path}: its columns are not those of this version's sweeps "
            f"(first differing: {_first_difference(header)}); write to a new file")


def load_results(path: str | Path) -> list[dict]:
    """The rows of a results file as dicts keyed by COLUMNS, typed (floats, ints, JSON
    lists, None for empty), in the order they were appended. [] if there is no file."""
    return _parse_rows(Path(path))[1]


def completed_keys(path: str | Path) -> set[str]:
    """The keys of the rows in a results file; ResultsFileError as ResultsFile gives it
    for a file it would not append to."""
    header, rows = _parse_rows(Path(path))
    _check_is_results_file(Path(path), header)
    return {row["key"] for row in rows}


class ResultsFile:
    """Appends rows to a results file, crash-safely (module docstring). Use as a context
    manager; ``keys`` holds the keys of the rows already in the file."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.keys: set[str] = set()
        self._file = None

    def __enter__(self) -> "ResultsFile":
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "a+b")
        except OSError as e:
            files = [p for p in self.path.parents if p.is_file()]
            why = f"{files[0]} is a file" if files else e.strerror
            raise ResultsFileError(f"{self.path}: cannot open it to append to ({why})") from None
        try:
            self._lock()
            header, rows = _parse_rows(self.path)
            _check_is_results_file(self.path, header)
            self._cut_unterminated_tail()
            if header is None:
                self._file.truncate(0)  # empty, or only a half-written header line
                self._write_line(HEADER_LINE)
            self.keys = {row["key"] for row in rows}
        except BaseException:
            self._file.close()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self._file.close()  # releases the lock
        self._file = None

    def append(self, row: dict) -> None:
        """Writes one row and forces it to disk before returning."""
        self._write_line(format_row(row))
        self.keys.add(row["key"])

    def _write_line(self, line: str) -> None:
        self._file.seek(0, os.SEEK_END)
        self._file.write(line.encode())
        self._file.flush()
        os.fsync(self._file.fileno())

    def _lock(self) -> None:
        if fcntl is None:
            return
        try:
            fcntl.flock(self._file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ResultsFileError(f"{self.path}: another sweep is writing to it") from None

    def _cut_unterminated_tail(self) -> None:
        """Truncates after the last newline: removes a row half-written by a kill."""
        size = self._file.seek(0, os.SEEK_END)
        if size == 0:
            return
        self._file.seek(max(0, size - 1))
        if self._file.read(1) == b"\n":
            return
        self._file.seek(0)
        data = self._file.read()
        self._file.truncate(data.rfind(b"\n") + 1)


def _first_difference(header) -> str:
    for i, name in enumerate(COLUMNS):
        if i >= len(header) or header[i] != name:
            return f"column {i} is {header[i] if i < len(header) else 'missing'!r}, " \
                   f"expected {name!r}"
    return f"extra column {header[len(COLUMNS)]!r}"
