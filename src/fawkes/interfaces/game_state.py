"""GameStateInterface: the state of a RoboCup soccer game."""

from __future__ import annotations

from enum import IntEnum
from typing import ClassVar

from fawkes.interface import Interface, Message, constant, field, ref

__all__ = ["GameStateInterface"]


class GameStateInterface(Interface):
    """Referee state of a soccer game (play mode, teams, score), as carried by the WorldInfo
    protocol.
    """

    GS_FROZEN: ClassVar[int] = constant("uint32", 0, "Play mode: frozen, no robot may move.")
    GS_PLAY: ClassVar[int] = constant("uint32", 1, "Play mode: regular play.")
    GS_KICK_OFF: ClassVar[int] = constant("uint32", 2, "Play mode: kick-off.")
    GS_DROP_BALL: ClassVar[int] = constant(
        "uint32", 3, "Play mode: dropped ball, either team may take it."
    )
    GS_PENALTY: ClassVar[int] = constant("uint32", 4, "Play mode: penalty shot.")
    GS_CORNER_KICK: ClassVar[int] = constant("uint32", 5, "Play mode: kick from a corner.")
    GS_THROW_IN: ClassVar[int] = constant("uint32", 6, "Play mode: throw-in.")
    GS_FREE_KICK: ClassVar[int] = constant("uint32", 7, "Play mode: free kick after a foul.")
    GS_GOAL_KICK: ClassVar[int] = constant("uint32", 8, "Play mode: kick from the goal area.")
    GS_HALF_TIME: ClassVar[int] = constant("uint32", 9, "Play mode: half-time break.")
    GS_SPL_INITIAL: ClassVar[int] = constant(
        "uint32", 0, "Standard Platform League: initial state."
    )
    GS_SPL_READY: ClassVar[int] = constant(
        "uint32", 1, "Standard Platform League: walk to the kick-off positions."
    )
    GS_SPL_SET: ClassVar[int] = constant(
        "uint32", 2, "Standard Platform League: wait for the kick-off."
    )
    GS_SPL_PLAY: ClassVar[int] = constant("uint32", 3, "Standard Platform League: playing.")
    GS_SPL_FINISHED: ClassVar[int] = constant(
        "uint32", 4, "Standard Platform League: the half or game is over."
    )

    class if_gamestate_team_t(IntEnum):
        """A team (matches the WorldInfo protocol's team values)."""

        #: No team in particular.
        TEAM_NONE = 0
        #: The cyan team.
        TEAM_CYAN = 1
        #: The magenta team.
        TEAM_MAGENTA = 2
        #: Cyan and magenta alike.
        TEAM_BOTH = 3

    class if_gamestate_goalcolor_t(IntEnum):
        """A goal colour (matches the WorldInfo protocol's values)."""

        #: The blue goal.
        GOAL_BLUE = 0
        #: The yellow goal.
        GOAL_YELLOW = 1

    class if_gamestate_half_t(IntEnum):
        """A half of the game (matches the WorldInfo protocol's values)."""

        #: The first half.
        HALF_FIRST = 0
        #: The second half.
        HALF_SECOND = 1

    class if_gamestate_role_t(IntEnum):
        """A robot's role (matches the WorldInfo protocol's values)."""

        #: Goalkeeper.
        ROLE_GOALIE = 0
        #: Defensive player.
        ROLE_DEFENDER = 1
        #: Left midfielder.
        ROLE_MID_LEFT = 2
        #: Right midfielder.
        ROLE_MID_RIGHT = 3
        #: Striker.
        ROLE_ATTACKER = 4

    game_state: int = field("uint32", "Play mode; one of the GS_* constants.")
    state_team: if_gamestate_team_t = field("if_gamestate_team_t", "Team the play mode applies to.")
    our_team: if_gamestate_team_t = field("if_gamestate_team_t", "Colour of our team.")
    our_goal_color: if_gamestate_goalcolor_t = field(
        "if_gamestate_goalcolor_t", "Colour of the goal we defend."
    )
    half: if_gamestate_half_t = field("if_gamestate_half_t", "Half being played.")
    kickoff: bool = field("bool", "True if we kick off.")
    role: if_gamestate_role_t = field("if_gamestate_role_t", "Role of this robot.")
    score_cyan: int = field("uint32", "Goals of the cyan team.")
    score_magenta: int = field("uint32", "Goals of the magenta team.")

    class SetTeamColorMessage(Message):
        """Change our team colour."""

        our_team: GameStateInterface.if_gamestate_team_t = ref()

    class SetKickoffMessage(Message):
        """Change whether we kick off."""

        kickoff: bool = ref()

    class SetStateTeamMessage(Message):
        """Change the team the play mode applies to."""

        state_team: GameStateInterface.if_gamestate_team_t = ref()
