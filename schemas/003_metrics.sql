-- phasegest feature store, schema version 3: objective evaluation metrics
-- (pg-metrics; definitions in docs/pg-metrics.md).
-- A run is one named comparison of generated motion with natural motion;
-- writing a run again replaces all of its rows (one transaction). Clips are
-- named by their file stem and are not tied to the clip table: evaluated
-- files need not be registered clips.

CREATE TABLE metric_run (
    run          TEXT PRIMARY KEY,
    params       TEXT NOT NULL,         -- canonical JSON: fps, joints, bin width, max speed, ...
    code_version TEXT NOT NULL,         -- e.g. "metrics/1"
    generated    INTEGER NOT NULL,      -- clips of each kind
    natural      INTEGER NOT NULL,
    computed_at  TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

-- The evaluated files: where each clip came from and which natural clip it
-- was paired with (same stem or session), if any.
CREATE TABLE metric_clip (
    run       TEXT NOT NULL REFERENCES metric_run(run) ON DELETE CASCADE,
    clip      TEXT NOT NULL,
    kind      TEXT NOT NULL CHECK (kind IN ('generated', 'natural')),
    path      TEXT NOT NULL,
    frames    INTEGER NOT NULL,
    fps       REAL NOT NULL,            -- the rate the metrics used
    pair      TEXT,                     -- natural clip compared with (generated only)
    PRIMARY KEY (run, clip, kind)
);

-- One value per clip and metric: acceleration (cm/s^2), jerk (cm/s^3),
-- speed (cm/s), hellinger_speed (vs the pooled natural set),
-- hellinger_speed_pair (vs the paired natural clip), dropped_speeds (above
-- the histogram range). clip '*' holds the summary of a kind: <metric>_mean
-- and <metric>_std over its clips, and (kind 'generated') the pooled
-- hellinger_speed the GENEA scripts report and hellinger_speed_joint_mean.
CREATE TABLE metric (
    run         TEXT NOT NULL REFERENCES metric_run(run) ON DELETE CASCADE,
    clip        TEXT NOT NULL,
    kind        TEXT NOT NULL CHECK (kind IN ('generated', 'natural')),
    name        TEXT NOT NULL,
    value       REAL,                   -- NULL when undefined
    computed_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    PRIMARY KEY (run, clip, kind, name)
);

-- The same metrics per joint (clip '*': over the pooled clips of a kind).
CREATE TABLE metric_joint (
    run       TEXT NOT NULL REFERENCES metric_run(run) ON DELETE CASCADE,
    clip      TEXT NOT NULL,
    kind      TEXT NOT NULL CHECK (kind IN ('generated', 'natural')),
    joint     TEXT NOT NULL,
    name      TEXT NOT NULL,
    value     REAL,
    PRIMARY KEY (run, clip, kind, joint, name)
) WITHOUT ROWID;

-- Per-joint speed histograms, non-empty bins only. Bin b covers
-- [lo, hi) cm/s (the last regular bin also its upper edge); the overflow
-- bin, when asked for, has hi NULL. Pooled histograms are a SUM away.
CREATE TABLE speed_histogram (
    run       TEXT NOT NULL REFERENCES metric_run(run) ON DELETE CASCADE,
    clip      TEXT NOT NULL,
    kind      TEXT NOT NULL CHECK (kind IN ('generated', 'natural')),
    joint     TEXT NOT NULL,
    bin       INTEGER NOT NULL,
    lo        REAL NOT NULL,
    hi        REAL,
    count     INTEGER NOT NULL,
    PRIMARY KEY (run, clip, kind, joint, bin)
) WITHOUT ROWID;
