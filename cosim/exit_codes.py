"""The exit codes of every command, written once: `uam-cosim --help` prints this table and the
table in docs/faults.md#exit-codes is checked against it (tests/test_cli_faults.py)."""
import textwrap

EXIT_OK, EXIT_DIVERGED, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_WRITE_FAILED = 0, 1, 2, 3, 4
EXIT_REGRESSION = 5

# (code, meaning, what is on disk); markdown, as docs/faults.md shows it.
EXIT_CODES = (
    ("0", "done",
     "the results folder, complete; in a campaign a divergence is a result, so a campaign whose runs all "
     "finished exits 0"),
    ("1", "a run diverged (the control law lost the vehicle or the link)",
     "its time series up to the divergence, marked in `run.json` (`\"status\": \"diverged\"`) and in the CSV's "
     "first line (`# diverged: ...`); in `compare` the other run and `table2.*` (`\"completed\": false`, "
     "`\"runs\"` naming the diverged one) too"),
    ("2", "bad input: a scenario or reference field, an argument, a damaged results folder, a `--scheduler` "
          "where no Dask scheduler answers, an `--out` that cannot be written or has no room for the output",
     "nothing: refused before anything flies, the message names the file and field, the argument or the path"),
    ("3", "failed: an internal error, a failed build, a missing tool (no C compiler to build with, an extra "
          "not installed), a controller FMU that fails (fmi2Fatal: docs/faults.md#divergence), or a failed board "
          "(`--target`: QEMU gone, a board that stops or never answers, a serial port error)",
     "a one-line message (`uam-cosim --debug COMMAND ...` shows the traceback); the failed run is `run.json` "
     "with `\"status\": \"failed\"` and the error (a lost board's time series kept up to the loss, first "
     "line `# failed: ...`; never a divergence); in `compare` the other controller still flies and is "
     "written, and `table2.json`'s `\"runs\"` says which failed; in a campaign the failed runs are absent "
     "from `runs.parquet` and `--resume FOLDER` flies them again"),
    ("4", "results not completely written (disk full, permission, ...) after the flight",
     "every run written before the fault; the message names what was not written"),
    ("5", "`regress`: a signal left its tube, or the run ends before the reference",
     "the run, `regress.json` (every signal's worst ratio to its tube) and a figure per failing signal"),
    ("130, 143", "interrupted (Ctrl-C) or terminated (SIGTERM)",
     "runs already written; the one in progress is removed, no temporary folder is left"),
)

# A command with several faults reports the most serious one.
SEVERITY = (EXIT_INTERNAL, EXIT_WRITE_FAILED, EXIT_DIVERGED, EXIT_OK)


def markdown_table():
    lines = ["| code | meaning | what is on disk |", "|---|---|---|"]
    return "\n".join(lines + [f"| {code} | {meaning} | {on_disk} |" for code, meaning, on_disk in EXIT_CODES])


def help_text(width=95):
    """The table as `--help` prints it: one paragraph per code, without markdown's backticks."""
    out = []
    for code, meaning, on_disk in EXIT_CODES:
        text = f"{meaning}. On disk: {on_disk}.".replace("`", "")
        out.append(textwrap.fill(text, width, initial_indent=f"  {code:<9}", subsequent_indent=" " * 11))
    return "\n".join(out)
