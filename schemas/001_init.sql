-- phasegest feature store, schema version 1.
-- Every per-clip product of a stage lives here; stages talk only through it.
-- Applied by the library's migrator inside one transaction; afterwards
-- PRAGMA user_version = 1.

-- One row per clip: a session's recording of one role.
CREATE TABLE clip (
    id        INTEGER PRIMARY KEY,
    name      TEXT NOT NULL UNIQUE,      -- e.g. trn_2023_v0_002_main-agent (file stem)
    session   TEXT,                      -- trn_2023_v0_002; NULL for a loose file
    split     TEXT,                      -- trn | val | tst | NULL
    role      TEXT,                      -- main-agent | interloctr | NULL
    fps       REAL,                      -- motion frame rate, once known
    frames    INTEGER,                   -- motion frames, once known
    samples   INTEGER,                   -- audio samples, once known
    sample_rate INTEGER,                 -- audio rate, once known
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE INDEX clip_session ON clip(session);

-- Source files of a clip, by kind (bvh, wav, tsv), with their content hash.
CREATE TABLE clip_source (
    clip_id   INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE,
    kind      TEXT NOT NULL,
    path      TEXT NOT NULL,
    hash      TEXT NOT NULL,             -- pg_hash64 of the bytes, 16 hex digits
    bytes     INTEGER NOT NULL,
    PRIMARY KEY (clip_id, kind)
);

-- Session metadata (metadata.csv), unknown columns kept as JSON.
CREATE TABLE session (
    name      TEXT PRIMARY KEY,          -- trn_2023_v0_002
    split     TEXT NOT NULL,
    main_speaker TEXT,
    main_fingers INTEGER,
    interloc_speaker TEXT,
    interloc_fingers INTEGER,
    extra     TEXT                       -- JSON object of other columns
);

-- Skeleton of a clip's BVH: header facts plus one row per joint.
CREATE TABLE skeleton (
    clip_id    INTEGER PRIMARY KEY REFERENCES clip(id) ON DELETE CASCADE,
    frame_time REAL NOT NULL,
    frames     INTEGER NOT NULL,
    channels   INTEGER NOT NULL,
    joints     INTEGER NOT NULL
);
CREATE TABLE joint (
    clip_id   INTEGER NOT NULL REFERENCES skeleton(clip_id) ON DELETE CASCADE,
    idx       INTEGER NOT NULL,          -- file pre-order, End Sites included
    name      TEXT NOT NULL,
    parent    INTEGER,                   -- idx of the parent, NULL for a root
    end_site  INTEGER NOT NULL,
    offset_x  REAL NOT NULL, offset_y REAL NOT NULL, offset_z REAL NOT NULL,
    channels  TEXT NOT NULL,             -- e.g. 'Xposition Yposition Zposition Zrotation Xrotation Yrotation'
    rot_order TEXT NOT NULL,             -- e.g. 'ZXY', '' without rotation channels
    chan_offset INTEGER NOT NULL,        -- first column of the joint in a frame
    PRIMARY KEY (clip_id, idx)
);

-- Features: a float32 matrix per (clip, name).
CREATE TABLE feature (
    clip_id   INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE,
    name      TEXT NOT NULL,             -- positions, velocities, rot6d, mfcc, ...
    rows      INTEGER NOT NULL,
    cols      INTEGER NOT NULL,
    data      BLOB NOT NULL,             -- rows*cols little-endian float32, row-major
    labels    TEXT NOT NULL,             -- JSON array of cols column names
    params    TEXT NOT NULL,             -- JSON object of the parameters that made it
    code_version TEXT NOT NULL,          -- the stage's algorithm version
    input_hash TEXT NOT NULL,            -- hash of inputs + params + code version
    data_hash TEXT NOT NULL,             -- hash of data, to compare stores
    stage     TEXT NOT NULL,             -- the stage that wrote it
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    PRIMARY KEY (clip_id, name)
);

-- Stage bookkeeping: a stage skips a clip whose key is unchanged.
CREATE TABLE stage_run (
    clip_id   INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE,
    stage     TEXT NOT NULL,             -- motion, audio, text, blocks, ...
    key       TEXT NOT NULL,             -- hash(input hashes, params, code version)
    params    TEXT NOT NULL,
    code_version TEXT NOT NULL,
    status    TEXT NOT NULL,             -- ok | failed
    message   TEXT,                      -- the error, for failed
    updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    PRIMARY KEY (clip_id, stage)
);

-- Transcript rows as read from the TSV.
CREATE TABLE word (
    clip_id   INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE,
    row       INTEGER NOT NULL,          -- 0-based TSV row
    start_s   REAL NOT NULL,
    end_s     REAL NOT NULL,
    word      TEXT NOT NULL,             -- as written
    missing   INTEGER NOT NULL,          -- 1 when pandas reads the word as NaN (NA, null, empty, ...)
    token     TEXT NOT NULL,             -- normalised for lookup ("nan" for a missing word)
    vocab_idx INTEGER NOT NULL,          -- 0 padding, 1 unknown, >= 2 a vocabulary word
    known     INTEGER NOT NULL,          -- 1 when the token is in the vocabulary
    start_frame INTEGER NOT NULL,
    end_frame INTEGER NOT NULL,
    PRIMARY KEY (clip_id, row)
);

-- Phrases: runs of words separated by pauses > 0.5 s.
CREATE TABLE phrase (
    clip_id   INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE,
    idx       INTEGER NOT NULL,
    start_s   REAL NOT NULL,
    end_s     REAL NOT NULL,
    first_row INTEGER NOT NULL,
    last_row  INTEGER NOT NULL,
    PRIMARY KEY (clip_id, idx)
);

-- Runs of exact-zero audio samples (>= 441), inclusive sample bounds.
CREATE TABLE silence (
    clip_id   INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE,
    idx       INTEGER NOT NULL,
    first_sample INTEGER NOT NULL,
    last_sample INTEGER NOT NULL,
    PRIMARY KEY (clip_id, idx)
);

-- Beats of the whole clip's audio, and its tempo (librosa 0.10.0 beat_track).
-- Frames are onset-envelope frames of `hop` samples, frame 0 centred on sample 0.
CREATE TABLE beat (
    clip_id   INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE,
    idx       INTEGER NOT NULL,
    frame     INTEGER NOT NULL,
    time_s    REAL NOT NULL,             -- frame * hop / the file's sample rate
    PRIMARY KEY (clip_id, idx)
);
CREATE TABLE tempo (
    clip_id   INTEGER PRIMARY KEY REFERENCES clip(id) ON DELETE CASCADE,
    bpm       REAL NOT NULL,             -- 0 when the onset envelope is all zero
    beats     INTEGER NOT NULL,          -- number of beat rows
    hop       INTEGER NOT NULL,          -- samples per envelope frame (1470)
    assumed_rate REAL NOT NULL           -- rate the analysis assumed: 22050 (reference) or the true one
);

-- VQ-VAE pieces: intervals of a clip's timeline, each with the beats of the
-- audio that cut it (train: the clip's own pieces, phrases cut at silences;
-- infer: a main-agent clip's phrases and the gaps between them).
CREATE TABLE piece (
    clip_id   INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE, -- the clip cut (its text/timeline)
    kind      TEXT NOT NULL,             -- train | infer
    idx       INTEGER NOT NULL,          -- in the reference's order
    audio_clip_id INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE, -- whose audio gave the beats
    start_sample INTEGER NOT NULL,       -- [start, end) of the audio
    end_sample INTEGER NOT NULL,
    start_frame INTEGER NOT NULL,        -- motion frames [start, end)
    end_frame INTEGER NOT NULL,
    tempo     REAL,
    raw_beats TEXT NOT NULL,             -- JSON array: tracker beats, piece-local frames
    beats     TEXT NOT NULL,             -- JSON array: corrected beats, piece-local frames
    status    TEXT NOT NULL,             -- ok | skipped
    reason    TEXT,                      -- why skipped
    PRIMARY KEY (clip_id, kind, idx)
);
-- Blocks: motion between consecutive corrected beats of a piece, per motion
-- clip they cut (train: the other role's motion and the clip's own; infer:
-- the interlocutor's motion for the main agent's timeline).
CREATE TABLE block (
    clip_id   INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE, -- clip whose motion the block is
    kind      TEXT NOT NULL,             -- train | infer
    source_clip_id INTEGER NOT NULL REFERENCES clip(id) ON DELETE CASCADE, -- piece.clip_id
    idx       INTEGER NOT NULL,          -- in the reference's order
    piece     INTEGER NOT NULL,          -- piece.idx
    beat_start INTEGER NOT NULL,         -- piece-local frames
    beat_end  INTEGER NOT NULL,
    start_frame INTEGER NOT NULL,        -- global frame, inclusive
    end_frame INTEGER NOT NULL,          -- global frame, exclusive
    PRIMARY KEY (clip_id, kind, source_clip_id, idx)
);
CREATE INDEX block_source ON block(source_clip_id, kind);

-- Word vectors: one vocabulary per imported file (by content hash). path,
-- bytes and mtime_ns let a later run recognise the file without reading it.
CREATE TABLE vocabulary (
    id        INTEGER PRIMARY KEY,
    path      TEXT NOT NULL,
    hash      TEXT NOT NULL UNIQUE,      -- content hash of the file
    bytes     INTEGER NOT NULL,          -- file size when imported / last seen
    mtime_ns  INTEGER NOT NULL,          -- file modification time, ns
    dim       INTEGER NOT NULL,
    words     INTEGER NOT NULL,          -- distinct words (indices 2 .. words+1)
    duplicates INTEGER NOT NULL,         -- repeated words skipped (first occurrence kept)
    row_vectors INTEGER NOT NULL,        -- vectors per vocab_vector row (>= 1)
    imported_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE INDEX vocabulary_file ON vocabulary(path, bytes, mtime_ns);
CREATE TABLE vocab_word (
    vocabulary_id INTEGER NOT NULL REFERENCES vocabulary(id) ON DELETE CASCADE,
    word      TEXT NOT NULL,
    idx       INTEGER NOT NULL,          -- >= 2; 0 and 1 are padding and unknown
    PRIMARY KEY (vocabulary_id, word)
) WITHOUT ROWID;
-- The vectors in index order, row_vectors of them per row (a row about fills
-- a page; a vector per word row made the import twice as slow). Word idx is in
-- the row with first_idx = idx - (idx - 2) % row_vectors, at float offset
-- (idx - first_idx) * dim.
CREATE TABLE vocab_vector (
    vocabulary_id INTEGER NOT NULL REFERENCES vocabulary(id) ON DELETE CASCADE,
    first_idx INTEGER NOT NULL,          -- idx of the row's first vector
    vectors   BLOB NOT NULL,             -- up to row_vectors * dim float32
    PRIMARY KEY (vocabulary_id, first_idx)
);

-- Normalisation statistics of a feature over a split.
CREATE TABLE norm_stats (
    feature   TEXT NOT NULL,
    split     TEXT NOT NULL,
    role      TEXT NOT NULL DEFAULT '',  -- '' = both roles
    cols      INTEGER NOT NULL,
    mean      BLOB NOT NULL,             -- cols float32
    std       BLOB NOT NULL,             -- cols float32 (ddof 0)
    frames    INTEGER NOT NULL,
    clips     INTEGER NOT NULL,
    input_hash TEXT NOT NULL,
    labels    TEXT NOT NULL,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    PRIMARY KEY (feature, split, role)
);

-- Models: configuration, tensors, optimiser state and training log.
CREATE TABLE model (
    id        INTEGER PRIMARY KEY,
    name      TEXT NOT NULL UNIQUE,
    kind      TEXT NOT NULL,             -- pae | vqvae | moe
    config    TEXT NOT NULL,             -- JSON
    parent_id INTEGER REFERENCES model(id),
    epoch     INTEGER NOT NULL DEFAULT 0,
    status    TEXT NOT NULL DEFAULT 'training', -- training | done
    rng_state BLOB,
    created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE TABLE model_tensor (
    model_id  INTEGER NOT NULL REFERENCES model(id) ON DELETE CASCADE,
    name      TEXT NOT NULL,             -- e.g. enc.conv1.weight, adam.m.enc.conv1.weight
    shape     TEXT NOT NULL,             -- JSON array
    data      BLOB NOT NULL,             -- float32
    PRIMARY KEY (model_id, name)
);
CREATE TABLE train_log (
    model_id  INTEGER NOT NULL REFERENCES model(id) ON DELETE CASCADE,
    epoch     INTEGER NOT NULL,
    train_loss REAL,
    val_loss  REAL,
    lr        REAL,
    extra     TEXT,                      -- JSON
    PRIMARY KEY (model_id, epoch)
);
