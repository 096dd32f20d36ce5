"""SkillerInterface: status of and commands to the skill execution engine."""

from __future__ import annotations

from enum import IntEnum

from fawkes.interface import Interface, Message, field, ref

__all__ = ["SkillerInterface"]


class SkillerInterface(Interface):
    """Skill execution engine: what it runs, how that goes, and messages to run or stop skills and
    to restart the Lua interpreter.
    """

    class SkillStatusEnum(IntEnum):
        """State of the current skill execution."""

        #: Nothing is running.
        S_INACTIVE = 0
        #: The skill string finished successfully.
        S_FINAL = 1
        #: The skill string is being executed.
        S_RUNNING = 2
        #: The skill string failed for good.
        S_FAILED = 3

    skill_string: str = field(
        "string", "The skill string being executed (its first 1023 bytes).", length=1024
    )
    error: str = field("string", "Why the skill failed, if it said so.", length=128)
    exclusive_controller: str = field(
        "string",
        "Serial (36 characters) of the interface instance in control; ExecSkillMessages from "
        "others are ignored. Take control with AcquireControlMessage and release it before you "
        "exit.",
        length=37,
    )
    msgid: int = field("uint32", "ID of the message being executed, or 0 when idle.")
    status: SkillStatusEnum = field("SkillStatusEnum", "State of the current execution.")

    class ExecSkillMessage(Message):
        """Run a skill string. It runs until it succeeds or fails, another skill string is sent, or
        a StopExecMessage arrives.
        """

        skill_string: str = ref()

    class RestartInterpreterMessage(Message):
        """Replace the Lua interpreter by a fresh one (for a wedged engine)."""

    class StopExecMessage(Message):
        """Stop the skill string that is running."""

    class AcquireControlMessage(Message):
        """Become the exclusive controller; the sending interface instance's serial is used."""

        steal_control: bool = field(
            "bool", "True to take control even if another instance holds it; use sparingly."
        )

    class ReleaseControlMessage(Message):
        """Give up exclusive control."""
