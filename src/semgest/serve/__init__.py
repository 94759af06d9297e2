"""``semgest serve``: a local web app (upload page + JSON API) on FastAPI and uvicorn.

::

    from semgest.serve import run
    run(port=8000, results_dir="results")       # http://127.0.0.1:8000/

:func:`create_app` builds the app around any synthesizer factory (tests pass a fake one).
"""

from semgest.errors import SemgestError

try:
    from semgest.serve.app import create_app, run
except ModuleNotFoundError as exc:  # the web stack is missing: say how to get it
    if exc.name not in {"fastapi", "starlette", "uvicorn", "multipart", "python_multipart"}:
        raise
    _MISSING = exc.name

    def create_app(*args, **kwargs):
        raise SemgestError(f"semgest serve needs FastAPI, uvicorn and python-multipart "
                           f"({_MISSING} is not installed): pip install 'semgest[serve]'")

    run = create_app

__all__ = ["create_app", "run"]
