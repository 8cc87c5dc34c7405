# pg-motion: extraction into a store, skip-if-unchanged, options, errors.
. tests/cli/_lib.sh
S=$T/s.db
P=tests/data/parity-inputs/parity_clip.bvh
CMU=tests/data/samples/bvh/cmu_01_01_ZYX_120fps.bvh
q() { sqlite3 "$S" "$1"; }

expect_ok "help" "$BIN/pg-motion" --help
grep -q "Usage: pg-motion" "$T/out" && ok || bad "help text"
expect_fail "no store" "expected --store" "$BIN/pg-motion" "$P"
expect_fail "no files" "expected at least one BVH file" "$BIN/pg-motion" --store "$S"
expect_fail "bad convention" "expected extrinsic or intrinsic, got 'sideways'" \
  "$BIN/pg-motion" --store "$S" --rot6d-convention sideways "$P"
expect_fail "bad split" "--split: expected trn, val or tst" "$BIN/pg-motion" --store "$S" --split dev "$P"
expect_fail "clip with two files" "exactly one FILE, got 2" "$BIN/pg-motion" --store "$S" --clip x "$P" "$P"
expect_fail "bad cut-off" "expected a positive number of Hz" "$BIN/pg-motion" --store "$S" --smooth-cutoff -3 "$P"
expect_fail "cut-off above Nyquist" "not below the Nyquist" "$BIN/pg-motion" --store "$S" --smooth-fps 5 "$P"

# the parity clip with the defaults
expect_ok "extract" "$BIN/pg-motion" --store "$S" "$P"
expect_eq "features" "$(q "SELECT group_concat(name || ':' || rows || 'x' || cols, ' ') FROM (SELECT * FROM feature ORDER BY name)")" \
  "positions:600x78 rot6d:600x150 velocities:600x78 vq_rotvec:600x54"
expect_eq "first labels" "$(q "SELECT json_extract(labels, '\$[3]') FROM feature WHERE name='positions'")" "b_root.x"
expect_eq "rot6d label" "$(q "SELECT json_extract(labels, '\$[0]') FROM feature WHERE name='rot6d'")" "b_l_foot.a1x"
expect_eq "skeleton" "$(q "SELECT frames || ' ' || channels || ' ' || joints FROM skeleton")" "600 498 110"
expect_eq "joint rows" "$(q "SELECT count(*) || ' ' || sum(end_site) FROM joint")" "110 27"
expect_eq "a joint row" "$(q "SELECT parent || ' ' || rot_order || ' ' || chan_offset FROM joint WHERE name='b_spine0'")" "1 ZXY 12"
expect_eq "channels text" "$(q "SELECT channels FROM joint WHERE name='b_spine0'")" "Xposition Yposition Zposition Zrotation Xrotation Yrotation"
expect_eq "an End Site row" "$(q "SELECT end_site || ' ' || channels || '|' || rot_order FROM joint WHERE name='b_l_foot_Nub'")" "1 |"
expect_eq "clip motion facts" "$(q "SELECT fps || ' ' || frames FROM clip WHERE name='parity_clip'")" "30.0 600"
expect_eq "source hash" "$(q "SELECT length(hash) FROM clip_source WHERE kind='bvh'")" "16"
expect_eq "stage ok" "$(q "SELECT status FROM stage_run WHERE stage='motion'")" "ok"

# unchanged: skipped; forced: recomputed
expect_ok "rerun" "$BIN/pg-motion" --store "$S" "$P"
grep -q "pg-motion: clip parity_clip: up to date, skipped" "$T/err" && ok || bad "skip message: $(cat "$T/err")"
t1=$(q "SELECT created_at FROM feature WHERE name='positions'")
sleep 0.01
expect_ok "force" "$BIN/pg-motion" --store "$S" --force "$P"
grep -q "up to date" "$T/err" && bad "forced run skipped" || ok
expect_eq "same data when forced" "$(q "SELECT count(*) FROM feature")" "4"

# a changed parameter recomputes and replaces the stage's features
expect_ok "intrinsic" "$BIN/pg-motion" --store "$S" --rot6d-convention intrinsic --with-rootvel "$P"
expect_eq "intrinsic features" "$(q "SELECT group_concat(name || ':' || cols, ' ') FROM (SELECT * FROM feature ORDER BY name)")" \
  "positions:78 rot6d_intrinsic:150 rot6d_rootvel:153 velocities:78 vq_rotvec:54"
expect_eq "rootvel tail label" "$(q "SELECT json_extract(labels, '\$[152]') FROM feature WHERE name='rot6d_rootvel'")" "body_world.vz"

# a changed input recomputes
cp "$P" "$T/parity_clip.bvh"
expect_ok "same content elsewhere" "$BIN/pg-motion" --store "$S" --rot6d-convention intrinsic --with-rootvel "$T/parity_clip.bvh"
grep -q "up to date" "$T/err" && ok || bad "same bytes at another path should be up to date"
sed -i '$ s/^0 /1 /' "$T/parity_clip.bvh"
expect_ok "changed input" "$BIN/pg-motion" --store "$S" "$T/parity_clip.bvh"
grep -q "up to date" "$T/err" && bad "changed input skipped" || ok

# GENEA naming gives session/split/role; --clip/--split/--role override
mkdir -p "$T/trn/main-agent/bvh"
cp "$P" "$T/trn/main-agent/bvh/trn_2023_v0_002_main-agent.bvh"
expect_ok "genea name" "$BIN/pg-motion" --store "$S" "$T/trn/main-agent/bvh/trn_2023_v0_002_main-agent.bvh"
expect_eq "genea clip" "$(q "SELECT session || ' ' || split || ' ' || role FROM clip WHERE name='trn_2023_v0_002_main-agent'")" \
  "trn_2023_v0_002 trn main-agent"
expect_ok "named clip" "$BIN/pg-motion" --store "$S" --clip mine --split val --role interloctr "$P"
expect_eq "named clip row" "$(q "SELECT split || ' ' || role FROM clip WHERE name='mine'")" "val interloctr"

# another skeleton: the default joint sets do not fit, a joints file does
before=$(q "SELECT count(*) FROM feature")
expect_fail "default joints on CMU" "cmu_01_01_ZYX_120fps.bvh: joint 'body_world' of the positions joint set is not in the skeleton" \
  "$BIN/pg-motion" --store "$S" "$CMU"
expect_eq "nothing written" "$(q "SELECT count(*) FROM feature")" "$before"
expect_fail "recorded failure" "not in the skeleton" "$BIN/pg-motion" --store "$S" --record-failure "$CMU"
expect_eq "failure row" "$(q "SELECT s.status FROM stage_run s JOIN clip c ON c.id = s.clip_id WHERE c.name='cmu_01_01_ZYX_120fps'")" "failed"
printf '[positions]\nHips LeftUpLeg LeftLeg Head LeftHand\n[rotations]\n*\n[vq]\nLeftArm LeftForeArm\n' > "$T/cmu.joints"
expect_ok "CMU with joints file" "$BIN/pg-motion" --store "$S" -j "$T/cmu.joints" "$CMU"
expect_eq "CMU features" "$(q "SELECT group_concat(f.name || ':' || f.rows || 'x' || f.cols, ' ') FROM (SELECT * FROM feature ORDER BY name) f JOIN clip c ON c.id = f.clip_id WHERE c.name='cmu_01_01_ZYX_120fps'")" \
  "positions:2752x15 rot6d:2752x186 velocities:2752x15 vq_rotvec:2752x6"
expect_ok "CMU smoothing rate" "$BIN/pg-motion" --store "$S" -j "$T/cmu.joints" --smooth-fps 30 "$CMU"
expect_eq "smoothing rate in params" "$(q "SELECT json_extract(params, '\$.smooth_fps') FROM stage_run s JOIN clip c ON c.id = s.clip_id WHERE c.name='cmu_01_01_ZYX_120fps'")" "30"
expect_eq "CMU fps" "$(q "SELECT fps FROM clip WHERE name='cmu_01_01_ZYX_120fps'")" "120.0"
expect_eq "CMU rotation order" "$(q "SELECT DISTINCT rot_order FROM joint j JOIN clip c ON c.id = j.clip_id WHERE c.name='cmu_01_01_ZYX_120fps' AND end_site = 0")" "ZYX"
expect_eq "CMU channels" "$(q "SELECT channels FROM joint j JOIN clip c ON c.id = j.clip_id WHERE c.name='cmu_01_01_ZYX_120fps' AND j.name='LeftLeg'")" "Zrotation Yrotation Xrotation"
expect_eq "failure replaced" "$(q "SELECT s.status FROM stage_run s JOIN clip c ON c.id = s.clip_id WHERE c.name='cmu_01_01_ZYX_120fps'")" "ok"
printf '[positions]\nHips\n[hands]\n' > "$T/bad.joints"
expect_fail "bad joints file" "bad.joints:3: unknown section '\[hands\]'" "$BIN/pg-motion" --store "$S" -j "$T/bad.joints" "$CMU"
expect_fail "missing joints file" "cannot open|No such file" "$BIN/pg-motion" --store "$S" -j "$T/none.joints" "$CMU"

# bad inputs: a clear message, the store as before, other files still done
before=$(q "SELECT count(*) FROM feature")
head -c 3000 "$P" > "$T/cut.bvh"
expect_fail "truncated BVH" "cut.bvh" "$BIN/pg-motion" --store "$S" "$T/cut.bvh"
expect_eq "store unchanged" "$(q "SELECT count(*) FROM feature")" "$before"
expect_fail "missing file" "none.bvh: cannot read: expected a BVH file" "$BIN/pg-motion" --store "$S" "$T/none.bvh"
cp "$P" "$T/good.bvh"
expect_fail "one bad of two" "cut.bvh" "$BIN/pg-motion" --store "$S" "$T/cut.bvh" "$T/good.bvh"
expect_eq "the good one stored" "$(q "SELECT count(*) FROM feature f JOIN clip c ON c.id = f.clip_id WHERE c.name='good'")" "4"

# A real joint named like a generated End Site (Spine_Nub beside Spine's End
# Site): its positions are its own forward kinematics (they once came from
# the End Site), and the store's joint names are unique.
rm -f "$S"*
expect_ok "End Site name clash" "$BIN/pg-motion" --store "$S" --joints-file tests/data/bvh/all_joints.txt \
  tests/data/bvh/endsite_name_clash.bvh
"$BIN/pg-store" export "$S" endsite_name_clash positions --csv > "$T/pos.csv"
expect_eq "Spine_Nub position (FK)" "$(tail -n 1 "$T/pos.csv" | cut -d, -f7-9)" "1.20383513,101.039337,0.685971498"
expect_eq "joint names unique" "$(q "SELECT group_concat(name || ':' || end_site, ' ') FROM (SELECT name, end_site FROM joint ORDER BY idx)")" \
  "Hips:0 Spine:0 Spine_Nub_1:1 Spine_Nub:0 Spine_Nub_Nub:1"
finish motion
