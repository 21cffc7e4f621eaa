"""The pipeline's exceptions: one tree, each of them mapped to an exit status and one line."""

import inspect

import pipeline.errors
from pipeline.cli.exits import EXIT_RUN_FAILED, EXIT_USAGE, exit_status
from pipeline.errors import ControllerStopped, PipelineError, RunError, WashoutOverflow


def _errors():
    return [c for _, c in inspect.getmembers(pipeline.errors, inspect.isclass)
            if c.__module__ == "pipeline.errors"]


def test_every_error_of_the_pipeline_is_a_pipeline_error_with_an_exit_status():
    errors = _errors()
    assert len(errors) >= 7 and all(issubclass(c, PipelineError) for c in errors)
    for cls in errors:
        exc = (WashoutOverflow("optimal", 1.5) if cls is WashoutOverflow
               else ControllerStopped("x", 1.5) if cls is ControllerStopped else cls("x"))
        status, line = exit_status(exc)
        assert status == (EXIT_RUN_FAILED if issubclass(cls, RunError) else EXIT_USAGE), cls
        assert line == f"robocue: error: {exc}" and "\n" not in line


def test_an_overflowing_washout_says_from_when():
    exc = WashoutOverflow("classical", 12.25)
    assert exc.t == 12.25 and "from t=12.250 s" in str(exc)
