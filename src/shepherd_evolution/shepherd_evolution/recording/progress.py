"""`ProgressReport`: how far a consumer of a graph's topics has got, for the lockstep sims.

A recorder and the live view's tap publish shepherd_msgs/RecorderProgress on
`/recorder_progress` (`shepherd_sim.conversions.RECORDER_PROGRESS`): for every stamped topic,
the stamp of the last message taken. They do so at most every `PERIOD` s while messages
arrive, and every `HEARTBEAT` s anyway; the last report says `closing`. A lockstep sim_node
holds its next tick while one of them lags (`shepherd_sim.recorder_gate`), so what they take
is complete whatever the load.
"""
from __future__ import annotations

import os
import time
import uuid

PERIOD = 0.01      # s between progress reports at most, while messages arrive
HEARTBEAT = 0.25   # s between progress reports at least


class ProgressReport:
    """Publish `last()` -> [(topic, stamp)] for `node`; `changed()` after every message."""

    def __init__(self, node, last):
        from shepherd_msgs.msg import RecorderProgress
        from shepherd_sim.conversions import RECORDER_PROGRESS, RECORDER_PROGRESS_QOS
        self.node, self.last = node, last
        self.msg = RecorderProgress(node=node.get_fully_qualified_name(),
                                    session=f'{os.getpid()}-{uuid.uuid4().hex[:12]}')
        self.publisher = node.create_publisher(RecorderProgress, RECORDER_PROGRESS,
                                               RECORDER_PROGRESS_QOS)
        self.reported = 0.0
        self.dirty = False
        self.closed = False
        self.timer = node.create_timer(PERIOD * 2, self._on_timer)
        self.report()

    def changed(self) -> None:
        """Note a message taken; report now unless the last report is under PERIOD s old."""
        self.dirty = True
        if time.monotonic() - self.reported >= PERIOD:
            self.report()

    def report(self, closing: bool = False) -> None:
        pairs = self.last()
        self.dirty = False
        msg = self.msg
        msg.closing = closing
        msg.topics = [t for t, _ in pairs]
        msg.stamps = [s for _, s in pairs]
        self.reported = time.monotonic()
        self.publisher.publish(msg)

    def _on_timer(self) -> None:
        if not self.closed and (self.dirty or time.monotonic() - self.reported >= HEARTBEAT):
            self.report()

    def close(self) -> None:
        """Say `closing` (nobody waits for this consumer any more) and stop the timer."""
        if self.closed:
            return
        self.closed = True
        try:
            self.report(closing=True)
        except Exception:  # the node is already shut down: nobody listens any more
            pass
        from rclpy.duration import Duration
        try:   # the closing report reaches the sims before the publisher goes
            self.node.destroy_timer(self.timer)
            self.publisher.wait_for_all_acked(Duration(seconds=1.0))
            self.node.destroy_publisher(self.publisher)
        except Exception:  # already destroyed with the node
            pass
