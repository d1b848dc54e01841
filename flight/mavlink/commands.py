"""COMMAND_LONG as MAVLink's command protocol has it: sent, answered by COMMAND_ACK, resent if not.

A command not answered within its ``retry_s`` goes out again with
``confirmation`` one higher (MAVLink "Command Protocol": the receiver may use
it to spot a repeat), at most ``retries`` times. MAV_RESULT_IN_PROGRESS is an
answer that says more is coming (PX4's gripper answers so at once, then
ACCEPTED when its ``PD_GRIPPER_TO`` has run out: ``payload_deliverer.cpp``). No
call blocks: the executor's loop ticks the tracker.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

MAV_RESULT_ACCEPTED = 0
MAV_RESULT_TEMPORARILY_REJECTED = 1
MAV_RESULT_IN_PROGRESS = 5
RESULT_NAMES = {
    0: "ACCEPTED",
    1: "TEMPORARILY_REJECTED",
    2: "DENIED",
    3: "UNSUPPORTED",
    4: "FAILED",
    5: "IN_PROGRESS",
    6: "CANCELLED",
}


@dataclass
class Command:
    """One command in flight: what was sent, each attempt's time, and the answers."""

    command: int
    params: tuple[float, ...]
    retry_s: float
    retries: int
    sent_at: list[float] = field(default_factory=list)
    answers: list[tuple[float, int]] = field(default_factory=list)
    expired: bool = False

    @property
    def result(self) -> int | None:
        """The last answer (None: none yet)."""
        return self.answers[-1][1] if self.answers else None

    @property
    def first_answer_at(self) -> float | None:
        return self.answers[0][0] if self.answers else None

    @property
    def done(self) -> bool:
        """Answered with a final result, or given up."""
        final = self.result is not None and self.result != MAV_RESULT_IN_PROGRESS
        return final or self.gave_up

    @property
    def gave_up(self) -> bool:
        return not self.answers and self.expired

    def result_name(self) -> str:
        if self.result is None:
            return "no answer"
        return RESULT_NAMES.get(self.result, str(self.result))

    def to_dict(self) -> dict[str, Any]:
        return {
            "command": self.command,
            "params": list(self.params),
            "sent_at": self.sent_at,
            "answers": [[t, RESULT_NAMES.get(r, str(r))] for t, r in self.answers],
        }


class CommandTracker:
    """Sends commands to one vehicle component and matches their COMMAND_ACKs."""

    def __init__(self, link: Any, target_system: int, target_component: int) -> None:
        self.link, self.target = link, (target_system, target_component)
        self.open: list[Command] = []

    def send(
        self, now: float, command: int, params: tuple[float, ...], retry_s: float, retries: int
    ) -> Command:
        padded = (tuple(params) + (0.0,) * 7)[:7]
        cmd = Command(command, padded, retry_s, retries)
        self.open = [c for c in self.open if c.command != command]
        self.open.append(cmd)
        self._send(now, cmd)
        return cmd

    def _send(self, now: float, cmd: Command) -> None:
        confirmation = min(len(cmd.sent_at), 255)
        self.link.mav.command_long_send(*self.target, cmd.command, confirmation, *cmd.params)
        cmd.sent_at.append(now)

    def on_ack(self, msg: Any, now: float) -> None:
        for cmd in self.open:
            if cmd.command == msg.command:
                cmd.answers.append((now, int(msg.result)))

    def tick(self, now: float) -> None:
        """Resend what went unanswered for its ``retry_s``; forget what is done."""
        for cmd in self.open:
            if not cmd.answers and not cmd.gave_up and now - cmd.sent_at[-1] >= cmd.retry_s:
                if len(cmd.sent_at) <= cmd.retries:
                    self._send(now, cmd)
                else:
                    cmd.expired = True
        self.open = [c for c in self.open if not c.done]
