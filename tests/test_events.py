"""events.jsonl: the direct writer gives json.dumps of every event, character for character."""

import io
import json
import math

import numpy as np

from swarmnav.codes import (
    EV_ARRIVAL,
    EV_DRONE_COLLISION,
    EV_FAULT,
    EV_FAULT_END,
    EV_LEADER,
    EV_MODE,
    EV_OBSTACLE_COLLISION,
    FAULT_KINDS,
    MODES,
)
from swarmnav.core.events import EventLog, decode


def test_written_lines_are_json_dumps_of_the_decoded_events():
    rng = np.random.default_rng(0)
    kinds = [EV_MODE, EV_FAULT, EV_FAULT_END, EV_OBSTACLE_COLLISION, EV_DRONE_COLLISION, EV_ARRIVAL, EV_LEADER]
    n = 5000
    kind = rng.choice(kinds, n)
    step = np.sort(rng.integers(0, 100000, n))
    drone = rng.integers(0, 100000, n)
    other = rng.integers(-1, len(MODES), n)
    value = rng.integers(0, len(MODES), n).astype(float)
    faults = (kind == EV_FAULT) | (kind == EV_FAULT_END)
    other[faults] = rng.integers(0, len(FAULT_KINDS), faults.sum())
    value[kind == EV_FAULT] = rng.choice([0.0, 1.0, 37.0, 1e6], (kind == EV_FAULT).sum())
    hits = kind == EV_OBSTACLE_COLLISION
    value[hits] = rng.choice([-0.1234567891234, -1e-17, 0.0, -math.inf, math.inf], hits.sum())
    for dt in (0.05, 0.1, 1.0 / 3.0):
        log = EventLog(dt)
        log.append((step, kind, drone, other, value), n)
        written = io.StringIO()
        log.write_jsonl(written)
        expected = "".join(json.dumps(e) + "\n" for e in decode((step, kind, drone, other, value), dt))
        assert written.getvalue() == expected
        assert [json.loads(line) for line in written.getvalue().splitlines()][:50] == log.as_list()[:50]
