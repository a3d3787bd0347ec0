"""docs/reliability.md: each class of fault, what mocapdmp does, and the tests that show it.

The table below is the source; the script checks that every test it names
exists (by collecting the suite), optionally runs them (``--run``, about
3 minutes on 2 cores) and records the outcome, and writes the page.
tests/test_reliability_doc.py checks that the page is current and that the
tests exist.

    python benchmarks/reliability.py [--run] [--check]
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "reliability.md"

FAULTS: list[tuple[str, str, list[str]]] = [
    (
        "Two commands write one file at once (two `import-amc` appending)",
        "Writers of a file take an advisory lock (`fcntl.flock` on a sidecar `.NAME.lock`, removed afterwards) and "
        "re-read the file under it, so every motion arrives; a writer waits up to 60 s "
        "(`MOCAPDMP_LOCK_TIMEOUT`), then stops with one line and changes nothing.",
        ["tests/cli/test_processes.py::test_concurrent_imports_keep_every_motion",
         "tests/cli/test_processes.py::test_lock_timeout_is_one_line_and_changes_nothing"],
    ),
    (
        "Ctrl-C at start-up, while options are parsed, while a file is read",
        "One line, `error: interrupted; no file was changed`, exit code 130, no traceback.",
        ["tests/cli/test_processes.py::test_ctrl_c_at_every_stage",
         "tests/cli/test_processes.py::test_sigint_from_outside_leaves_files_whole"],
    ),
    (
        "Ctrl-C while a file is written (h5py would swallow it)",
        "SIGINT is deferred across the atomic write; the write is rolled back (the old file stays byte for byte), "
        "exit 130. A checkpoint is finished instead: a second Ctrl-C while training's checkpoint is written "
        "does not lose it.",
        ["tests/cli/test_processes.py::test_ctrl_c_at_every_stage",
         "tests/cli/test_processes.py::test_ctrl_c_twice_while_a_checkpoint_is_written_keeps_it",
         "tests/io/test_hdf5.py::test_interrupted_write_leaves_old_file",
         "tests/io/test_atomic.py::test_rollback_keeps_the_old_file",
         "tests/io/test_atomic.py::test_finish_writes_in_full_then_says_so",
         "tests/io/test_atomic.py::test_ignored_sigint_stays_ignored"],
    ),
    (
        "A process killed during a write (kill -9, power loss)",
        "Outputs are written to a temporary file in the same folder, fsynced, then renamed; temporary files older "
        "than an hour are removed on the next write to that folder.",
        ["tests/io/test_hdf5_hardening.py::test_stale_temporary_files_cleaned_on_next_write"],
    ),
    (
        "`fetch-cmu`: an HTML page, a cut or truncated body, a damaged manifest",
        "Every ASF and AMC is parsed before it is stored; the length is checked against `Content-Length`; a cut "
        "transfer resumes with a byte range; a body without a length is confirmed with a range request; a "
        "damaged `manifest.json` is ignored with a warning and every file checked again.",
        ["tests/services/test_demo_fetch.py::test_fetch_refuses_an_html_page",
         "tests/services/test_demo_fetch.py::test_fetch_detects_a_cut_without_content_length",
         "tests/services/test_demo_fetch.py::test_fetch_resumes_with_byte_ranges",
         "tests/services/test_demo_fetch.py::test_fetch_retries_a_dropped_connection",
         "tests/services/test_demo_fetch.py::test_fetch_ignores_a_damaged_manifest"],
    ),
    (
        "`fetch-cmu`: a server that answers everything, absurd trial lists",
        "Probing stops after 3 missing trials in a row and never passes trial 99; `--trials` is checked (1-99) "
        "before anything is downloaded; folders the command made are removed if nothing was stored in them.",
        ["tests/services/test_demo_fetch.py::test_fetch_probing_is_bounded",
         "tests/services/test_demo_fetch.py::test_fetch_probing_stops_after_a_run_of_misses",
         "tests/services/test_demo_fetch.py::test_fetch_checks_trials_before_any_download",
         "tests/services/test_demo_fetch.py::test_fetch_leaves_no_empty_folder"],
    ),
    (
        "A crafted or inconsistent HDF5 file (missing arrays, wrong types or shapes, a declared 25 TiB array, "
        "links to other files)",
        "Every array is checked against the schema (type, dimensions, shape relative to the others) and against "
        "the file (its data stored, not only declared; no external links, external storage or virtual datasets) "
        "before anything is allocated: one line naming the file and the array, `info` included.",
        ["tests/io/test_hdf5_hardening.py::test_crafted_dataset_files",
         "tests/io/test_hdf5_hardening.py::test_crafted_checkpoints",
         "tests/io/test_hdf5_hardening.py::test_external_storage_refused",
         "tests/io/test_hdf5.py::test_foreign_files",
         "tests/io/test_hdf5.py::test_newer_schema_refused"],
    ),
    (
        "Flipped bytes in an HDF5 file",
        "Every numeric array is written with HDF5's Fletcher-32 filter and every text with its SHA-256; a mismatch "
        "is one line (`damaged: ... checksum`), and `generate` on such a model writes nothing. Files written "
        "before the checksums still read.",
        ["tests/io/test_hdf5_hardening.py::test_every_array_is_checksummed",
         "tests/io/test_hdf5_hardening.py::test_flipped_bytes_are_detected",
         "tests/io/test_hdf5_hardening.py::test_changed_text_is_detected",
         "tests/io/test_hdf5_hardening.py::test_files_without_checksums_still_read"],
    ),
    (
        "An ASF hierarchy that is no tree (cycles, a bone its own parent, listed twice, `root` as a child)",
        "Refused when the ASF is read, with the line and the cycle spelled out; every skeleton read is a tree "
        "under `root`.",
        ["tests/io/test_parser_edges.py::test_asf_hierarchy_must_be_a_tree",
         "tests/io/test_parser_edges.py::test_every_bone_reachable_once",
         "tests/test_fuzz.py::test_fuzz_asf"],
    ),
    (
        "Non-finite numbers (`nan`, `inf`, `1e999`, `id 1e400`)",
        "Refused everywhere with file and line, except `nan` in AMC values and dataset motions, where it marks a "
        "missing value, and `inf` in ASF limits (unbounded); writers refuse infinite values.",
        ["tests/io/test_parser_edges.py::test_amc_edges_refused_with_line",
         "tests/io/test_parser_edges.py::test_nan_reads_as_missing_in_both_readers",
         "tests/io/test_parser_edges.py::test_asf_numbers_refused",
         "tests/io/test_parser_edges.py::test_asf_infinite_limits_allowed",
         "tests/io/test_parser_edges.py::test_amc_radians_overflow_refused",
         "tests/io/test_parser_edges.py::test_writers_refuse_infinity"],
    ),
    (
        "Odd text: UTF-16, byte-order marks, control characters, stray carriage returns, non-ASCII digits and "
        "spaces, huge tokens",
        "UTF-16 and UTF-32 are named as such; a UTF-8 byte-order mark is skipped (and an ASF kept byte for byte); "
        "any control character but tab, a `\\r` inside a line and a non-ASCII space are refused with line and "
        "column; at most 80 characters of a token are quoted.",
        ["tests/io/test_parser_edges.py::test_encodings_named",
         "tests/io/test_parser_edges.py::test_utf8_bom_and_crlf_are_read",
         "tests/io/test_parser_edges.py::test_huge_token_is_quoted_short",
         "tests/io/test_amc.py::test_malformed_amc"],
    ),
    (
        "The fast and the strict AMC reader disagreeing",
        "Both implement one grammar; a hypothesis property test checks that they return the same values or the "
        "same error on valid files and on near misses (edge bytes inserted or replaced).",
        ["tests/io/test_amc_agreement.py::test_valid_files_read_the_same",
         "tests/io/test_amc_agreement.py::test_near_misses_agree",
         "tests/io/test_amc_agreement.py::test_control_characters_refused_by_both"],
    ),
    (
        "Any input file at all (fuzzing)",
        "The AMC, ASF, BVH and HDF5 readers raise only mocapdmp's own errors, one line each (a few seconds in the "
        "suite; `MOCAPDMP_FUZZ_SECONDS=60` for a longer run).",
        ["tests/test_fuzz.py::test_fuzz_amc", "tests/test_fuzz.py::test_fuzz_amc_file_reader",
         "tests/test_fuzz.py::test_fuzz_asf", "tests/test_fuzz.py::test_fuzz_bvh", "tests/test_fuzz.py::test_fuzz_hdf5"],
    ),
    (
        "An unexpected error, a full disk, no memory",
        "The CLI maps every exception to one line and exit code 1 (unexpected ones say they are a bug; "
        "`MOCAPDMP_DEBUG=1` adds the traceback); bad paths are one line too.",
        ["tests/cli/test_errors.py::test_unexpected_errors_are_one_line",
         "tests/cli/test_errors.py::test_debug_shows_the_traceback",
         "tests/cli/test_errors.py::test_multi_line_messages_become_one_line",
         "tests/cli/test_errors.py::test_bad_paths_are_one_line",
         "tests/cli/test_dataset_commands.py::test_malformed_input_one_line_exit_1_nothing_written"],
    ),
    (
        "A motion on another skeleton added to a dataset; a checkpoint given where motions are expected",
        "A motion whose skeleton differs (bone lengths, directions, units, hierarchy) is refused with the first "
        "difference; a checkpoint is named as one instead of an empty list of motions; dataset errors name the "
        "file.",
        ["tests/io/test_hdf5_hardening.py::test_motion_on_another_skeleton_refused",
         "tests/io/test_hdf5_hardening.py::test_checkpoint_as_dataset_says_so",
         "tests/io/test_hdf5_hardening.py::test_errors_name_the_file_for_every_reader",
         "tests/io/test_hdf5.py::test_add_refuses_other_skeleton"],
    ),
]  # fmt: skip


def test_ids() -> list[str]:
    return sorted({t for _, _, tests in FAULTS for t in tests})


def collected() -> set[str]:
    """Test ids the suite collects (parametrised ids reduced to their function)."""
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *sorted({t.split("::")[0] for t in test_ids()})],
        cwd=ROOT, capture_output=True, text=True,
    )  # fmt: skip
    return {line.split("[")[0] for line in proc.stdout.splitlines() if "::" in line}


def missing_tests() -> list[str]:
    found = collected()
    return [t for t in test_ids() if t not in found]


def table_text() -> str:
    lines = ["| fault | what mocapdmp does | tests |", "| --- | --- | --- |"]
    for fault, behaviour, tests in FAULTS:
        shown = "<br>".join(f"`{t.split('/', 1)[1]}`" for t in tests)
        lines.append(f"| {fault} | {behaviour} | {shown} |")
    return "\n".join(lines)


def render(outcome: str | None) -> str:
    intro = [
        "# Reliability",
        "",
        "What mocapdmp does when things go wrong, by class of fault, and the tests that show it. Written by",
        "`benchmarks/reliability.py` from its table; `tests/test_reliability_doc.py` checks that this page is",
        "current and that every test named here exists.",
        "",
        "The rules behind it: bad input gets one line naming the file (and line, or array) and what was",
        "expected, exit code 1 (2 for usage errors, 130 for Ctrl-C), never a traceback; outputs are written",
        "atomically, never over an existing file without `--force`, by one writer at a time; files are data",
        "(HDF5 and JSON, nothing unpickled) and are checked before they are trusted.",
        "",
    ]
    return "\n".join(intro) + "\n" + table_text() + "\n" + (f"\n{outcome}\n" if outcome else "")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="run the tests and record the outcome")
    parser.add_argument("--check", action="store_true", help="only check that the page is current")
    args = parser.parse_args()
    missing = missing_tests()
    if missing:
        raise SystemExit(f"tests named in the table do not exist: {', '.join(missing)}")
    if args.check:
        current = DOC.read_text() if DOC.exists() else ""
        raise SystemExit(0 if table_text() in current else "docs/reliability.md is out of date")
    outcome = None
    if args.run:
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *test_ids()], cwd=ROOT,
                              capture_output=True, text=True)  # fmt: skip
        summary = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr.strip()[-200:]
        from _report import machine  # noqa: PLC0415 - the tests load this module without benchmarks/ on the path

        fuzz = os.environ.get("MOCAPDMP_FUZZ_SECONDS", "1")
        outcome = (f"Last run of these tests: {dt.date.today().isoformat()}, {machine()}, each fuzz test for "
                   f"{fuzz} s (`MOCAPDMP_FUZZ_SECONDS={fuzz}`): `{summary.strip('= ')}`.")  # fmt: skip
    elif DOC.exists() and "Last run of these tests" in DOC.read_text():
        outcome = DOC.read_text().rstrip().rsplit("\n", 1)[-1]
    DOC.write_text(render(outcome))
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
