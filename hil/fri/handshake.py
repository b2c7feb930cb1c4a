"""The two common KRL handshakes by which a remote asks the KRC's KRL program to switch MON <-> CMD.

The remote cannot switch the FRI state itself: the KRL program on the KRC calls ``friStart()`` and
``friStop()``. The remote asks through the KRL block of its command packets (``$FRI_FRM_...``) and
watches ``intf.state`` in the measurements. Both handshakes are implemented by :class:`FriRemote`
(asking) and :class:`MockKrc` (the KRL program answering); ``Handshake`` picks one in either config.

**Stanford** (:attr:`Handshake.STANFORD`, the Stanford FRI Library 1.2 and its KRL ``FRIControl``): the
remote writes ``$FRI_FRM_INT[16]`` (``krl.intData[15]``) = 10 to ask for command mode and 20 to ask
for monitor mode, and keeps writing it until ``intf.state`` changes; then 0. The KRL side::

    LOOP
      IF ($FRI_FRM_INT[16] == 10) AND ($FRISTATE == #MON) THEN
        WAIT FOR ($FRIQUALITY >= #PERFECT)       ; optional: most scripts wait for PERFECT
        $FRI_TO_INT[16] = 10                     ; acknowledge
        friStart(1.0)
      ENDIF
      IF ($FRI_FRM_INT[16] == 20) AND ($FRISTATE == #CMD) THEN
        $FRI_TO_INT[16] = 20
        friStop()
      ENDIF
    ENDLOOP

**Bool flag** (:attr:`Handshake.BOOL_FLAG`, as in KUKA's FRI demo programs): ``$FRI_FRM_BOOL[1]``
(bit 0 of ``krl.boolData``) is TRUE while the remote wants command mode, FALSE otherwise; level
triggered::

    LOOP
      WAIT FOR $FRI_FRM_BOOL[1]
      WAIT FOR ($FRIQUALITY >= #PERFECT)
      friStart(1.0)
      WAIT FOR NOT $FRI_FRM_BOOL[1]
      friStop()
    ENDLOOP

The mock acknowledges in ``$FRI_TO_INT[16]`` for both (10 after friStart, 20 after friStop), which a
remote may but need not read.
"""

from __future__ import annotations

from enum import IntEnum, StrEnum

__all__ = ["BOOL_FLAG_BIT", "STANFORD_INT_INDEX", "Handshake", "Request", "read_request", "request_for",
           "write_request"]

#: 0-based index in ``krl.intData`` of ``$FRI_FRM_INT[16]`` / ``$FRI_TO_INT[16]``.
STANFORD_INT_INDEX = 15
#: Bit of ``krl.boolData`` holding ``$FRI_FRM_BOOL[1]``.
BOOL_FLAG_BIT = 0x0001


class Handshake(StrEnum):
    """Which KRL handshake the remote and the KRL program use (see the module docstring)."""

    STANFORD = "stanford"  # $FRI_FRM_INT[16] = 10 start, 20 stop
    BOOL_FLAG = "bool_flag"  # $FRI_FRM_BOOL[1] TRUE: want CMD, FALSE: want MON


class Request(IntEnum):
    """What the remote asks for (the values are those of the Stanford handshake)."""

    NONE = 0
    START = 10  # to command mode
    STOP = 20  # to monitor mode


def write_request(krl, handshake: Handshake, request: Request) -> None:
    """Write ``request`` into a command packet's KRL block ``krl`` (a CMD_DTYPE["krl"] view)."""
    if handshake is Handshake.STANFORD:
        krl["intData"][STANFORD_INT_INDEX] = int(request)
    else:
        flags = int(krl["boolData"])
        # Only START sets the flag; STOP and NONE both mean "not command mode" for a level-triggered flag.
        krl["boolData"] = (flags | BOOL_FLAG_BIT) if request is Request.START else (flags & ~BOOL_FLAG_BIT)


def request_for(handshake: Handshake, want_command: bool, state: int) -> Request:
    """The request a remote that wants command mode (or not) writes, the KRC being in ``state``.

    Stanford: START while it wants CMD and the KRC is not there, STOP while it wants MON and the KRC is
    in CMD, else NONE (0). Bool flag: START (TRUE) whenever it wants CMD, else STOP (FALSE).
    """
    if handshake is Handshake.BOOL_FLAG:
        return Request.START if want_command else Request.STOP
    cmd = int(state) == 2
    if want_command:
        return Request.NONE if cmd else Request.START
    return Request.STOP if cmd else Request.NONE


def read_request(krl, handshake: Handshake) -> Request:
    """The request a command packet's KRL block carries, as the KRL program reads it.

    Bool flag: TRUE reads as START and FALSE as STOP (level triggered: the program stops when in CMD and
    does nothing in MON). Stanford: 10 START, 20 STOP, anything else NONE.
    """
    if handshake is Handshake.STANFORD:
        value = int(krl["intData"][STANFORD_INT_INDEX])
        return Request(value) if value in (10, 20) else Request.NONE
    return Request.START if int(krl["boolData"]) & BOOL_FLAG_BIT else Request.STOP
