"""runtime/errors.py run_cli: one mapping of errors to exit codes for every command line."""

from runtime.errors import EXIT_INTERRUPTED, InputError, WorkFailed, run_cli


def test_run_cli_maps_errors_to_exit_codes(capsys):
    def raising(error):
        @run_cli
        def main(argv=None):
            raise error
        return main

    assert raising(InputError("bad --out"))() == 2 and capsys.readouterr().err == "error: bad --out\n"
    assert raising(WorkFailed("parity"))() == 1 and capsys.readouterr().err == "failed: parity\n"
    assert raising(OSError(28, "No space left on device"))() == 2
    assert raising(InputError("Traceback (most recent call last):\n  ...\nDataError: x.json: NaN"))() == 2
    assert capsys.readouterr().err.endswith("error: DataError: x.json: NaN\n")
    assert raising(KeyboardInterrupt())() == EXIT_INTERRUPTED
