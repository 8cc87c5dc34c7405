-- phasegest feature store, schema version 2: inspection views and the
-- record of each stage's default parameters.
-- Views only read the tables of version 1; `sqlite3 store.db` users query
-- them directly (docs/queries.md has worked examples).

-- The parameters a stage uses when given no options, as it last recorded
-- them: features made with other parameters are one join away.
CREATE TABLE stage_defaults (
    stage        TEXT PRIMARY KEY,
    code_version TEXT NOT NULL,
    params       TEXT NOT NULL,           -- canonical JSON, comparable as text
    updated_at   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

-- One row per clip: identity, lengths, and how much each stage produced.
CREATE VIEW clip_overview AS
SELECT c.id, c.name AS clip, c.session, c.split, c.role, c.frames, c.fps,
       CASE WHEN c.fps > 0 THEN c.frames / c.fps END AS motion_seconds,
       c.samples, c.sample_rate,
       CASE WHEN c.sample_rate > 0 THEN 1.0 * c.samples / c.sample_rate END AS audio_seconds,
       (SELECT count(*) FROM feature f WHERE f.clip_id = c.id) AS features,
       (SELECT count(*) FROM word w WHERE w.clip_id = c.id) AS words,
       (SELECT count(*) FROM phrase p WHERE p.clip_id = c.id) AS phrases
FROM clip c;

-- Every feature matrix without its data.
CREATE VIEW feature_overview AS
SELECT c.name AS clip, c.split, c.role, f.name AS feature, f.rows, f.cols, f.stage,
       f.code_version, f.params, f.input_hash, f.data_hash, length(f.data) AS bytes, f.created_at
FROM feature f JOIN clip c ON c.id = f.clip_id;

-- Features made with parameters other than their stage's current defaults.
CREATE VIEW feature_nondefault AS
SELECT c.name AS clip, f.name AS feature, f.stage, f.params, d.params AS default_params
FROM feature f JOIN clip c ON c.id = f.clip_id JOIN stage_defaults d ON d.stage = f.stage
WHERE f.params != d.params;

-- Out-of-vocabulary rate of each transcript.
CREATE VIEW clip_oov AS
SELECT c.name AS clip, c.split, c.role, count(*) AS words, sum(w.known = 0) AS unknown,
       1.0 * sum(w.known = 0) / count(*) AS oov_rate
FROM word w JOIN clip c ON c.id = w.clip_id
GROUP BY c.id;

-- Every VQ-VAE block with its length in frames.
CREATE VIEW block_length AS
SELECT b.kind, c.name AS clip, c.split, c.role, s.name AS source_clip, b.piece, b.idx,
       b.start_frame, b.end_frame, b.end_frame - b.start_frame AS frames
FROM block b JOIN clip c ON c.id = b.clip_id JOIN clip s ON s.id = b.source_clip_id;

-- Tempo estimate and beat rate of each clip's audio.
CREATE VIEW clip_tempo AS
SELECT c.name AS clip, c.split, c.role, t.bpm AS tempo_bpm, t.beats,
       1.0 * c.samples / c.sample_rate AS seconds,
       t.beats * 60.0 / (1.0 * c.samples / c.sample_rate) AS beats_per_minute
FROM tempo t JOIN clip c ON c.id = t.clip_id
WHERE c.sample_rate > 0 AND c.samples > 0;

-- Share of each clip's audio that is exact-zero silence runs.
CREATE VIEW clip_silence AS
SELECT c.name AS clip, c.split, c.role, count(s.idx) AS runs,
       coalesce(sum(s.last_sample - s.first_sample + 1), 0) AS silent_samples,
       1.0 * coalesce(sum(s.last_sample - s.first_sample + 1), 0) / c.samples AS silence_share
FROM clip c LEFT JOIN silence s ON s.clip_id = c.id
WHERE c.samples > 0
GROUP BY c.id;

-- Phrases with their duration and word count.
CREATE VIEW phrase_length AS
SELECT c.name AS clip, c.split, c.role, p.idx, p.start_s, p.end_s,
       p.end_s - p.start_s AS seconds, p.last_row - p.first_row + 1 AS words
FROM phrase p JOIN clip c ON c.id = p.clip_id;

-- Where each stage stands: clips per status.
CREATE VIEW stage_status AS
SELECT stage, status, count(*) AS clips, max(updated_at) AS last_run
FROM stage_run GROUP BY stage, status;

-- Clips a stage failed on, with the error.
CREATE VIEW failed_run AS
SELECT c.name AS clip, r.stage, r.message, r.updated_at
FROM stage_run r JOIN clip c ON c.id = r.clip_id
WHERE r.status = 'failed';
