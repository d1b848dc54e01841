"""The compile's progress in the status (viewer.session.solvers)."""

from __future__ import annotations

import threading

import schemas
from viewer.session.solvers import SolverWatch, solvers_text


def progress(state: str, compiled: int, first: int = 0) -> schemas.SolverProgress:
    return schemas.SolverProgress(
        state=state, compiled=compiled, total=19, first_compiled=first, first_total=7
    )


def test_the_line_says_how_many_are_compiled_and_whether_the_defaults_are_in():
    assert solvers_text(progress("compiling", 3, 3)).startswith("solvers: 3 of 19 compiled")
    assert "the default request's first: 3 of 7" in solvers_text(progress("compiling", 3, 3))
    assert "the default request's are in" in solvers_text(progress("compiling", 9, 7))
    assert solvers_text(progress("done", 19, 7)).startswith("solvers: 19 of 19 compiled")
    assert solvers_text(progress("cached", 19, 7)) == "" and solvers_text(None) == ""


class Service:
    def __init__(self, states: list[schemas.SolverProgress | None]) -> None:
        self.states = states
        self.asked = 0

    def readyz(self) -> schemas.Readiness:
        state = self.states[min(self.asked, len(self.states) - 1)]
        self.asked += 1
        return schemas.Readiness(
            ready=True,
            workers_ready=1,
            workers=[],
            queue_depth=0,
            queue_limit=4,
            store="ok",
            detail="",
            solvers=state,
        )


def test_the_watch_asks_until_the_compile_ends(monkeypatch):
    from viewer.session import solvers

    monkeypatch.setattr(solvers, "POLL_S", 0.01)
    lines: list[str] = []
    done = threading.Event()
    service = Service(
        [progress("compiling", 1, 1), progress("compiling", 7, 7), progress("done", 19, 7)]
    )

    def said(text: str) -> None:
        lines.append(text)
        if text.startswith("solvers: 19"):
            done.set()

    watch = SolverWatch(service, said)
    assert done.wait(5.0)
    watch.close()
    assert [line.split(" (")[0].split(":")[1] for line in lines] == [
        " 1 of 19 compiled",
        " 7 of 19 compiled",
        " 19 of 19 compiled",
    ]
    asked = service.asked
    threading.Event().wait(0.1)
    assert service.asked == asked, "no more asking once done"


def test_a_service_that_cannot_say_is_not_asked():
    class Old:
        pass

    watch = SolverWatch(Old(), lambda text: None)
    assert not watch._thread.is_alive()
