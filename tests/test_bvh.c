/* Tests of the BVH parser, writer, synthetic clips and the number
 * parser/formatter underneath them. */
#include "check.h"
#include "motion/pg_bvh.h"
#include "synth/pg_bvh_synth.h"
#include "util/pg_numparse.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Parses len bytes from an exact-size heap copy (no NUL after it, so a read
 * past the end shows up under ASan). */
static int parse_n(pg_bvh *b, const char *text, size_t len, const pg_bvh_opts *opts,
                   pg_err *err)
{
    char *copy = malloc(len ? len : 1);
    memcpy(copy, text, len);
    int rc = pg_bvh_parse(b, copy, len, "t.bvh", opts, err);
    free(copy);
    return rc;
}

static int parse_s(pg_bvh *b, const char *text, const pg_bvh_opts *opts, pg_err *err)
{
    return parse_n(b, text, strlen(text), opts, err);
}

/* The parse must fail with "t.bvh:LINE: " and a message containing want. */
static void expect_err_n(const char *text, size_t len, const pg_bvh_opts *opts, int line,
                         const char *want, int srcline)
{
    pg_bvh b;
    pg_err err = {0};
    int rc = parse_n(&b, text, len, opts, &err);
    char head[64];
    snprintf(head, sizeof head, "t.bvh:%d: ", line);
    if (rc == 0) {
        check_fail_at(__FILE__, srcline, "parse succeeded, expected error '%s'", want);
        pg_bvh_free(&b);
        return;
    }
    if (strncmp(err.msg, head, strlen(head)) != 0 || !strstr(err.msg, want))
        check_fail_at(__FILE__, srcline, "error '%s', expected '%s...%s'", err.msg, head, want);
    else
        check_pass();
    CHECK(b.joints == NULL && b.motion == NULL && b.njoints == 0);
}
#define EXPECT_ERR(text, opts, line, want)                                                   \
    expect_err_n(text, strlen(text), opts, line, want, __LINE__)

/* A small file with most features: two roots, End Sites, 6 and 3 channels,
 * mixed rotation orders, positions in unusual order, ':' and blanks in names. */
static const char *small_bvh =
    "HIERARCHY\n"
    "ROOT mixamorig:Hips\n"
    "{\n"
    "  OFFSET 1 2 3\n"
    "  CHANNELS 6 Zposition Xposition Yposition Yrotation Xrotation Zrotation\n"
    "  JOINT Left Arm {\n"
    "    OFFSET .5 5. -0\n"
    "    CHANNELS 3 Xrotation Yrotation Zrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 1e+02 4.44089e-16\n"
    "    }\n"
    "  }\n"
    "  JOINT b:spine\n"
    "  {\n"
    "    OFFSET 0 10 0\n"
    "    CHANNELS 3 Zrotation Yrotation Xrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 1 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "ROOT prop\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 3 Xposition Yposition Zposition\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.00834202\n"
    "1 2 3 4 5 6 7 8 9 10 11 12 13 14 15\n"
    "-0 .5 5. 1e+02 4.44089e-16 -1.5E-3 +2 0 0 0 0 0 0 0 1\n";

static void test_small_layout(void)
{
    pg_bvh b;
    pg_err err = {0};
    CHECK(parse_s(&b, small_bvh, NULL, &err) == 0);
    CHECK_MSG(err.msg[0] == 0, "%s", err.msg);
    CHECK(b.njoints == 6);
    CHECK(b.nchannels == 15);
    CHECK(b.nframes == 2);
    CHECK_NEAR(1.0 / b.frame_time, 119.875, 1e-3);
    CHECK(b.frame_time == 0.00834202);
    CHECK(strcmp(b.joints[0].name, "mixamorig:Hips") == 0 && b.joints[0].parent == -1);
    CHECK(strcmp(b.joints[1].name, "Left Arm") == 0 && b.joints[1].parent == 0);
    CHECK(strcmp(b.joints[2].name, "Left Arm_Nub") == 0 && b.joints[2].is_end_site);
    CHECK(b.joints[2].parent == 1 && b.joints[2].nchannels == 0);
    CHECK(strcmp(b.joints[3].name, "b:spine") == 0 && b.joints[3].parent == 0);
    CHECK(strcmp(b.joints[4].name, "b:spine_Nub") == 0 && b.joints[4].parent == 3);
    CHECK(strcmp(b.joints[5].name, "prop") == 0 && b.joints[5].parent == -1);
    /* Root: Zp Xp Yp Yr Xr Zr. */
    const pg_joint *r = &b.joints[0];
    CHECK(r->nchannels == 6 && r->chan_offset == 0);
    CHECK(strcmp(r->rot_order, "YXZ") == 0);
    CHECK(r->rot_col[0] == 3 && r->rot_col[1] == 4 && r->rot_col[2] == 5);
    CHECK(r->pos_col[0] == 1 && r->pos_col[1] == 2 && r->pos_col[2] == 0);
    CHECK(r->channels[0] == PG_ZPOS && r->channels[3] == PG_YROT);
    CHECK(r->offset[0] == 1 && r->offset[1] == 2 && r->offset[2] == 3);
    const pg_joint *a = &b.joints[1];
    CHECK(strcmp(a->rot_order, "XYZ") == 0 && a->chan_offset == 6);
    CHECK(a->rot_col[0] == 0 && a->rot_col[2] == 2 && a->pos_col[0] == -1);
    CHECK(a->offset[0] == 0.5 && a->offset[1] == 5.0 && a->offset[2] == 0 && signbit(a->offset[2]));
    CHECK(b.joints[2].offset[1] == 100 && b.joints[2].offset[2] == 4.44089e-16);
    CHECK(strcmp(b.joints[3].rot_order, "ZYX") == 0 && b.joints[3].chan_offset == 9);
    const pg_joint *pr = &b.joints[5];
    CHECK(pr->rot_order[0] == 0 && pr->rot_col[0] == -1 && pr->chan_offset == 12);
    CHECK(pr->pos_col[0] == 0 && pr->pos_col[1] == 1 && pr->pos_col[2] == 2);
    CHECK(b.motion[0] == 1 && b.motion[14] == 15);
    const double *m = b.motion + 15;
    CHECK(m[0] == 0 && signbit(m[0]) && m[1] == 0.5 && m[2] == 5 && m[3] == 100);
    CHECK(m[4] == 4.44089e-16 && m[5] == -1.5e-3 && m[6] == 2 && m[14] == 1);
    CHECK(pg_bvh_find(&b, "b:spine") == 3);
    CHECK(pg_bvh_find(&b, "Left Arm_Nub") == 2);
    CHECK(pg_bvh_find(&b, "nope") == -1);
    pg_bvh_free(&b);
    CHECK(b.joints == NULL && b.njoints == 0);
    pg_bvh_free(&b); /* twice is harmless */
}

static const char *tiny(const char *tail);

/* The same text with CRLF line ends, tabs, odd spacing and a BOM. */
static void test_crlf_tabs(void)
{
    size_t n = strlen(small_bvh);
    char *t = malloc(3 + 2 * n + 1);
    size_t o = 0;
    memcpy(t, "\xef\xbb\xbf", 3);
    o = 3;
    for (size_t i = 0; i < n; i++) {
        if (small_bvh[i] == '\n') {
            t[o++] = '\r';
            t[o++] = '\n';
        } else if (small_bvh[i] == ' ' && i + 1 < n && small_bvh[i + 1] == ' ') {
            t[o++] = '\t';
            i++;
        } else {
            t[o++] = small_bvh[i];
        }
    }
    pg_bvh a, b;
    pg_err err = {0};
    CHECK(parse_s(&a, small_bvh, NULL, &err) == 0);
    CHECK(parse_n(&b, t, o, NULL, &err) == 0);
    CHECK_MSG(err.msg[0] == 0, "%s", err.msg);
    CHECK(b.njoints == a.njoints && b.nframes == a.nframes && b.nchannels == a.nchannels);
    int same = b.njoints == a.njoints;
    for (size_t i = 0; same && i < a.njoints; i++)
        same = strcmp(a.joints[i].name, b.joints[i].name) == 0;
    CHECK(same);
    CHECK(memcmp(a.motion, b.motion, a.nframes * a.nchannels * sizeof(double)) == 0);
    pg_bvh_free(&b);
    /* Any blank between values. */
    CHECK(parse_s(&b, tiny("Frames: 1\nFrame Time: 0.1\n\v1\f\v2\t \r3 \r\n"), NULL, &err) == 0);
    CHECK(b.nframes == 1 && b.motion[0] == 1 && b.motion[1] == 2 && b.motion[2] == 3);
    pg_bvh_free(&b);
    /* Without a final newline, and with trailing blanks and blank lines. */
    CHECK(parse_n(&b, small_bvh, n - 1, NULL, &err) == 0 && b.nframes == 2);
    pg_bvh_free(&b);
    char *t2 = malloc(n + 64);
    memcpy(t2, small_bvh, n);
    strcpy(t2 + n, "  \t\n\n \r\n");
    CHECK(parse_s(&b, t2, NULL, &err) == 0 && b.nframes == 2);
    pg_bvh_free(&b);
    pg_bvh_free(&a);
    free(t2);
    free(t);
}

static void test_samples(void)
{
    pg_bvh b;
    pg_err err = {0};
    CHECK(pg_bvh_read(&b, check_data("parity-inputs/parity_clip.bvh"), NULL, &err) == 0);
    CHECK_MSG(err.msg[0] == 0, "%s", err.msg);
    size_t ends = 0;
    int all6 = 1;
    for (size_t i = 0; i < b.njoints; i++) {
        ends += (size_t)b.joints[i].is_end_site;
        if (!b.joints[i].is_end_site &&
            (b.joints[i].nchannels != 6 || strcmp(b.joints[i].rot_order, "ZXY") != 0 ||
             b.joints[i].rot_col[0] != 3 || b.joints[i].pos_col[2] != 2))
            all6 = 0;
    }
    CHECK(b.njoints == 110 && ends == 27 && all6);
    CHECK(b.nchannels == 498 && b.nframes == 600 && b.frame_time == 0.0333333);
    CHECK(strcmp(b.joints[0].name, "body_world") == 0 && b.joints[0].parent == -1);
    CHECK(strcmp(b.joints[1].name, "b_root") == 0 && b.joints[1].parent == 0);
    long hn = pg_bvh_find(&b, "b_head_null_Nub");
    CHECK(hn > 0 && b.joints[hn].is_end_site &&
          strcmp(b.joints[b.joints[hn].parent].name, "b_head_null") == 0);
    CHECK(b.motion[0] == -1.10707 && b.motion[7] == 91.5);
    CHECK(b.motion[600 * 498 - 1] == 4.23213);
    long sp = pg_bvh_find(&b, "b_spine0");
    CHECK(sp >= 0 && b.joints[sp].chan_offset == 12 && b.joints[sp].offset[1] == 2.52216);
    pg_bvh_free(&b);

    CHECK(pg_bvh_read(&b, check_data("samples/genea2023_skeleton.bvh"), NULL, &err) == 0);
    ends = 0;
    for (size_t i = 0; i < b.njoints; i++)
        ends += (size_t)b.joints[i].is_end_site;
    CHECK(b.njoints == 110 && ends == 27 && b.nchannels == 498 && b.nframes == 1);
    pg_bvh_free(&b);

    CHECK(pg_bvh_read(&b, check_data("samples/bvh/cmu_01_01_ZYX_120fps.bvh"), NULL, &err) == 0);
    ends = 0;
    for (size_t i = 0; i < b.njoints; i++)
        ends += (size_t)b.joints[i].is_end_site;
    CHECK(b.njoints == 38 && ends == 7 && b.nframes == 2752);
    CHECK(b.nchannels == 6 + 30 * 3 && b.frame_time == 0.0083333);
    CHECK(b.joints[0].nchannels == 6 && strcmp(b.joints[0].rot_order, "ZYX") == 0);
    CHECK(b.joints[1].nchannels == 3 && strcmp(b.joints[1].rot_order, "ZYX") == 0);
    CHECK(b.motion[0] == 9.3722);
    pg_bvh_free(&b);

    CHECK(pg_bvh_read(&b, check_data("samples/bvh/mocapbank_ZXY_30fps.bvh"), NULL, &err) == 0);
    ends = 0;
    for (size_t i = 0; i < b.njoints; i++)
        ends += (size_t)b.joints[i].is_end_site;
    CHECK(b.njoints == 24 && ends == 5 && b.nframes == 455);
    CHECK(b.nchannels == 6 + 18 * 3 && b.frame_time == 0.033333);
    CHECK(strcmp(b.joints[2].rot_order, "ZXY") == 0 && b.motion[0] == -44.0003);
    pg_bvh_free(&b);

    CHECK(pg_bvh_read(&b, "tests/data/no-such-file.bvh", NULL, &err) != 0);
    CHECK(strstr(err.msg, "no-such-file.bvh") != NULL);
}

static const char *tiny_head =
    "HIERARCHY\n"
    "ROOT r\n"
    "{\n"
    "\tOFFSET 0 0 0\n"
    "\tCHANNELS 3 Xposition Yposition Zposition\n"
    "}\n"
    "MOTION\n";

/* tiny_head + tail, in a static buffer. */
static const char *tiny(const char *tail)
{
    static char buf[4096];
    snprintf(buf, sizeof buf, "%s%s", tiny_head, tail);
    return buf;
}

static void test_frame_counts(void)
{
    pg_bvh b;
    pg_err err = {0};
    pg_bvh_opts acc = {1, 0, 0};
    /* Fewer frames than declared. */
    EXPECT_ERR(tiny("Frames: 3\nFrame Time: 0.1\n1 2 3\n4 5 6\n"), NULL, 8,
               "header says Frames: 3 but the data has 2 frames");
    CHECK(parse_s(&b, tiny("Frames: 3\nFrame Time: 0.1\n1 2 3\n4 5 6\n"), &acc, &err) == 0);
    CHECK(b.nframes == 2 && b.motion[5] == 6);
    pg_bvh_free(&b);
    /* More: only the declared count is read. */
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: 0.1\n1 2 3\n4 5 6\n\n7 8 9\n"), NULL, 8,
               "header says Frames: 1 but the data has 3 frames");
    CHECK(parse_s(&b, tiny("Frames: 1\nFrame Time: 0.1\n1 2 3\n4 5 6\n7 8 x y\n"), &acc, &err) == 0);
    CHECK(b.nframes == 1 && b.motion[2] == 3);
    pg_bvh_free(&b);
    /* Zero frames. */
    CHECK(parse_s(&b, tiny("Frames: 0\nFrame Time: 0.1\n"), NULL, &err) == 0);
    CHECK(b.nframes == 0 && b.motion == NULL && b.nchannels == 3);
    pg_bvh_free(&b);
    CHECK(parse_s(&b, tiny("Frames: 0\nFrame Time: 0.1"), NULL, &err) == 0);
    pg_bvh_free(&b);
    /* A truncated last line. */
    EXPECT_ERR(tiny("Frames: 2\nFrame Time: 0.1\n1 2 3\n4 5"), NULL, 11,
               "expected 3 values in frame 2, got 2 (a truncated file?)");
    CHECK(parse_s(&b, tiny("Frames: 2\nFrame Time: 0.1\n1 2 3\n4 5"), &acc, &err) == 0);
    CHECK(b.nframes == 1);
    pg_bvh_free(&b);
    /* Wrong counts inside stay errors even when accepting mismatches. */
    EXPECT_ERR(tiny("Frames: 3\nFrame Time: 0.1\n1 2 3\n4 5\n7 8 9\n"), &acc, 11,
               "expected 3 values in frame 2, got 2");
    EXPECT_ERR(tiny("Frames: 2\nFrame Time: 0.1\n1 2 3\n4 5 6 7 8\n"), NULL, 11,
               "expected 3 values in frame 2, got 5");
    /* A huge declared count: an error about the count, no huge allocation. */
    EXPECT_ERR(tiny("Frames: 999999999999999\nFrame Time: 0.1\n1 2 3\n"), NULL, 8,
               "header says Frames: 999999999999999 but the data has 1 frames");
    CHECK(parse_s(&b, tiny("Frames: 999999999999999\nFrame Time: 0.1\n1 2 3\n"), &acc, &err) == 0);
    CHECK(b.nframes == 1);
    pg_bvh_free(&b);
    EXPECT_ERR(tiny("Frames: 99999999999999999999\nFrame Time: 0.1\n"), NULL, 8,
               "expected a frame count (0 or more) after 'Frames:', got '99999999999999999999'");
    /* max_frames. */
    pg_bvh_opts mf = {0, 0, 2};
    EXPECT_ERR(tiny("Frames: 3\nFrame Time: 0.1\n1 2 3\n4 5 6\n7 8 9\n"), &mf, 12,
               "expected at most 2 frames");
}

static void test_errors(void)
{
    pg_bvh_opts acc = {1, 0, 0};
    EXPECT_ERR("", NULL, 1, "expected 'HIERARCHY', got end of file");
    EXPECT_ERR(" \n\n  \r\n", NULL, 1, "expected 'HIERARCHY', got end of file (an empty file)");
    EXPECT_ERR("HELLO world", NULL, 1, "expected 'HIERARCHY' at the start of a BVH file, got 'HELLO'");
    expect_err_n("\0\0\0\x01garbage", 11, NULL, 1, "control byte 0x00 (a binary file?)", __LINE__);
    expect_err_n("HIERARCHY\nROOT a\0b\n", 19, NULL, 2, "control byte 0x00", __LINE__);
    EXPECT_ERR("\x89PNG\r\n\x1a\n", NULL, 1, "got '\\x89PNG'");
    EXPECT_ERR("HIERARCHY\nROOT \xff\xfe\n{", NULL, 2, "expected a UTF-8 joint name after ROOT");
    EXPECT_ERR("HIERARCHY\nROOT \xc0\xaf\n{", NULL, 2, "UTF-8"); /* overlong */
    EXPECT_ERR("HIERARCHY\n", NULL, 1, "expected 'ROOT', got end of file");
    EXPECT_ERR("HIERARCHY\nJOINT a\n", NULL, 2, "expected 'ROOT', got 'JOINT'");
    EXPECT_ERR("HIERARCHY\nMOTION\n", NULL, 2, "expected 'ROOT' before MOTION");
    EXPECT_ERR("HIERARCHY\nROOT\n{\n", NULL, 3, "expected a joint name after ROOT, got '{'");
    EXPECT_ERR("HIERARCHY\nROOT", NULL, 2, "expected a joint name after ROOT, got end of file");
    EXPECT_ERR("HIERARCHY\nROOT a\n", NULL, 2, "expected '{' after ROOT name, got end of file");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nJOINT b\nOFFSET 1 2 3\n", NULL, 6,
               "expected '{' after JOINT name, got 'OFFSET'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\n", NULL, 3,
               "expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint 'a', got end of file");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0\n", NULL, 4,
               "expected the Z value of OFFSET, got end of file");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 abc 0\n", NULL, 4,
               "expected the Y value of OFFSET, got 'abc'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 nan 0\n", NULL, 4,
               "got 'nan' (NaN and Inf are not allowed)");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 -Infinity 0\n", NULL, 4,
               "(NaN and Inf are not allowed)");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 1e999 0\n", NULL, 4,
               "got '1e999' (out of the range of a double)");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0x10 0\n", NULL, 4, "got '0x10'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nOFFSET 0 0 0\n", NULL, 5,
               "expected one OFFSET in joint 'a', got a second one (first at line 4)");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nCHANNELS 1 Xposition\n}\n", NULL, 5,
               "expected OFFSET in joint 'a' before '}'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 7 Xposition\n", NULL, 5,
               "expected a channel count 0..6 after CHANNELS, got '7'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 12\n", NULL, 5,
               "expected a channel count 0..6 after CHANNELS, got '12'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS\n", NULL, 5,
               "expected a channel count 0..6 after CHANNELS, got end of file");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 2 Xposition Wrotation\n", NULL, 5,
               "expected a channel name (Xposition Yposition Zposition Xrotation Yrotation "
               "Zrotation) as channel 2 of 2 of joint 'a', got 'Wrotation'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition\n}\n", NULL, 6,
               "as channel 3 of 3 of joint 'a', got '}'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Xrotation\n",
               NULL, 5, "expected each channel once in joint 'a', got Xrotation twice");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nCHANNELS 0\n", NULL, 6,
               "expected one CHANNELS line in joint 'a', got a second one (first at line 5)");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nEnd\n{\n", NULL, 7,
               "expected 'Site' after 'End', got '{'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nEnd Site\nOFFSET 0 0 0\n",
               NULL, 7, "expected '{' after End Site, got 'OFFSET'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nEnd Site\n{\n"
               "CHANNELS 1 Xrotation\n", NULL, 8,
               "expected OFFSET or '}' in the End Site of 'a', got 'CHANNELS'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nEnd Site\n{\n}\n",
               NULL, 8, "expected OFFSET in End Site 'a_Nub' before '}'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nFOO\n", NULL, 6,
               "expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint 'a', got 'FOO'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\n}\n", NULL, 7,
               "expected 'ROOT' or 'MOTION', got '}'");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nJOINT a\n{\n", NULL, 6,
               "expected a unique joint name, got 'a' again (first at line 2)");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\nMOTION\n", NULL, 6,
               "expected at least one channel in the hierarchy before MOTION");
    EXPECT_ERR("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\n", NULL, 6,
               "expected 'ROOT' or 'MOTION', got end of file");
    /* MOTION section. */
    EXPECT_ERR(tiny(""), NULL, 7, "expected 'Frames:' after MOTION, got end of file");
    EXPECT_ERR(tiny("Frame: 3\n"), NULL, 8, "expected 'Frames:' after MOTION, got 'Frame:'");
    EXPECT_ERR(tiny("Frames:"), NULL, 8, "expected a frame count (0 or more) after 'Frames:', got end of file");
    EXPECT_ERR(tiny("Frames: -1\n"), NULL, 8, "expected a frame count (0 or more) after 'Frames:', got '-1'");
    EXPECT_ERR(tiny("Frames: 1.5\n"), NULL, 8, "got '1.5'");
    EXPECT_ERR(tiny("Frames: 1\n"), NULL, 8, "expected 'Frame Time:' after the frame count, got end of file");
    EXPECT_ERR(tiny("Frames: 1\nFrame Rate: 30\n"), NULL, 9, "expected 'Frame Time:' after the frame count, got 'Rate:'");
    EXPECT_ERR(tiny("Frames: 1\nFrameTime: 30\n"), NULL, 9, "expected 'Frame Time:' after the frame count, got 'FrameTime:'");
    EXPECT_ERR(tiny("Frames: 1\nFrame Time:\n"), NULL, 9,
               "expected a frame time in seconds after 'Frame Time:', got end of file");
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: 0\n1 2 3\n"), NULL, 9,
               "expected a positive frame time after 'Frame Time:', got '0'");
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: -0.1\n1 2 3\n"), NULL, 9, "expected a positive frame time");
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: inf\n1 2 3\n"), NULL, 9, "(NaN and Inf are not allowed)");
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: 0.1 1 2 3\n"), NULL, 9,
               "expected the end of the line after the frame time, got '1'");
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: 0.1\n1 x 3\n"), NULL, 10,
               "expected a number (value 2 of frame 1), got 'x'");
    EXPECT_ERR(tiny("Frames: 2\nFrame Time: 0.1\n1 2 3\n1 2 3.5.6\n"), NULL, 11,
               "expected a number (value 3 of frame 2), got '3.5.6'");
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: 0.1\n1 NaN 3\n"), NULL, 10,
               "got 'NaN' (NaN and Inf are not allowed)");
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: 0.1\n1 -inf 3\n"), &acc, 10, "(NaN and Inf are not allowed)");
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: 0.1\n1 2e400 3\n"), NULL, 10,
               "got '2e400' (out of the range of a double)");
#define NUL_FRAME "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\n" \
                  "Frame Time: 0.1\n1\0\n"
    expect_err_n(NUL_FRAME, sizeof NUL_FRAME - 1, NULL, 10, "control byte 0x00", __LINE__);
    EXPECT_ERR(tiny("Frames: 1\nFrame Time: 0.1\n1 2 \xff\xfe\n"), NULL, 10,
               "expected a number (value 3 of frame 1), got '\\xff\\xfe'");
}

/* Builds a flat skeleton (one root, n children) or a chain n deep. */
static char *make_skeleton(size_t n, int chain, size_t *len)
{
    size_t cap = 128 + n * 80;
    char *t = malloc(cap);
    size_t o = (size_t)snprintf(t, cap, "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
    for (size_t i = 0; i < n; i++) {
        o += (size_t)snprintf(t + o, cap - o, "JOINT j%zu\n{\nOFFSET 0 1 0\nCHANNELS 0\n%s", i,
                              chain ? "" : "}\n");
    }
    if (chain)
        for (size_t i = 0; i < n; i++)
            t[o++] = '}';
    o += (size_t)snprintf(t + o, cap - o, "\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n");
    *len = o;
    return t;
}

static void test_bounds(void)
{
    pg_bvh b;
    pg_err err = {0};
    size_t len;
    /* More joints than the default bound: a clear error, no crash. */
    char *t = make_skeleton(70000, 0, &len);
    expect_err_n(t, len, NULL, 6 + 5 * 65535, "expected at most 65536 joints (the max_joints bound)",
                 __LINE__);
    free(t);
    /* Deep nesting: fine within the bound (no recursion). */
    t = make_skeleton(60000, 1, &len);
    CHECK(parse_n(&b, t, len, NULL, &err) == 0);
    CHECK_MSG(err.msg[0] == 0, "%s", err.msg);
    CHECK(b.njoints == 60001 && b.joints[60000].parent == 59999 && b.nframes == 1);
    pg_bvh_free(&b);
    free(t);
    t = make_skeleton(300000, 1, &len);
    expect_err_n(t, len, NULL, 6 + 4 * 65535, "expected at most 65536 joints", __LINE__);
    pg_bvh_opts big = {0, 400000, 0};
    CHECK(parse_n(&b, t, len, &big, &err) == 0 && b.njoints == 300001);
    pg_bvh_free(&b);
    free(t);
    pg_bvh_opts few = {0, 10, 0};
    CHECK(pg_bvh_read(&b, check_data("samples/genea2023_skeleton.bvh"), &few, &err) != 0);
    CHECK(strstr(err.msg, "genea2023_skeleton.bvh:") && strstr(err.msg, "expected at most 10 joints"));

    /* 1 MB lines: a name, a bad first token, a frame line. */
    size_t mb = 1 << 20;
    char *big_line = malloc(mb + 256);
    memcpy(big_line, "HIERARCHY\nROOT ", 15);
    memset(big_line + 15, 'n', mb);
    strcpy(big_line + 15 + mb, "\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 1\n2\n");
    CHECK(parse_s(&b, big_line, NULL, &err) == 0 && strlen(b.joints[0].name) == mb);
    pg_bvh_free(&b);
    memset(big_line, 'x', mb);
    expect_err_n(big_line, mb, NULL, 1, "got 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...'", __LINE__);
    char *frame = malloc(4096 + 2 * mb);
    const char *fh = tiny("Frames: 1\nFrame Time: 0.1\n");
    size_t o = strlen(fh);
    memcpy(frame, fh, o);
    for (size_t i = 0; i < mb / 2; i++) {
        frame[o++] = '1';
        frame[o++] = ' ';
    }
    expect_err_n(frame, o, NULL, 10, "expected 3 values in frame 1, got 524288", __LINE__);
    free(frame);
    free(big_line);
}

/* Every prefix of a valid file either parses or fails with a located
 * message; random byte changes never crash. */
static void test_truncation_and_noise(void)
{
    size_t n = strlen(small_bvh);
    int ok_msgs = 1, parsed_full = 0;
    for (size_t k = 0; k <= n; k++) {
        pg_bvh b;
        pg_err err = {0};
        if (parse_n(&b, small_bvh, k, NULL, &err) == 0) {
            if (k >= n - 1)
                parsed_full = 1;
            pg_bvh_free(&b);
        } else if (strncmp(err.msg, "t.bvh:", 6) != 0 ||
                   (!strstr(err.msg, "expected") && !strstr(err.msg, "header says Frames:"))) {
            ok_msgs = 0;
            fprintf(stderr, "prefix %zu: %s\n", k, err.msg);
        }
    }
    CHECK(ok_msgs && parsed_full);
    char *t = malloc(n);
    uint64_t s = 12345;
    int ok = 1;
    for (int trial = 0; trial < 3000; trial++) {
        memcpy(t, small_bvh, n);
        for (int e = 0; e < 1 + trial % 4; e++) {
            s = s * 6364136223846793005ULL + 1442695040888963407ULL;
            t[(s >> 33) % n] = (char)(s >> 13);
        }
        pg_bvh b;
        pg_err err = {0};
        if (parse_n(&b, t, n, trial % 2 ? NULL : &(pg_bvh_opts){1, 0, 0}, &err) == 0)
            pg_bvh_free(&b);
        else if (strncmp(err.msg, "t.bvh:", 6) != 0)
            ok = 0;
    }
    CHECK(ok);
    free(t);
}

static int same_hierarchy(const pg_bvh *a, const pg_bvh *b)
{
    if (a->njoints != b->njoints || a->nchannels != b->nchannels || a->nframes != b->nframes ||
        a->frame_time != b->frame_time)
        return 0;
    for (size_t i = 0; i < a->njoints; i++) {
        const pg_joint *x = &a->joints[i], *y = &b->joints[i];
        if (strcmp(x->name, y->name) || x->parent != y->parent ||
            x->is_end_site != y->is_end_site || x->nchannels != y->nchannels ||
            x->chan_offset != y->chan_offset || strcmp(x->rot_order, y->rot_order) ||
            memcmp(x->channels, y->channels, (size_t)x->nchannels) ||
            memcmp(x->offset, y->offset, sizeof x->offset) ||
            memcmp(x->rot_col, y->rot_col, sizeof x->rot_col) ||
            memcmp(x->pos_col, y->pos_col, sizeof x->pos_col))
            return 0;
    }
    return 1;
}

static void test_roundtrip(void)
{
    pg_bvh a, b;
    pg_err err = {0};
    /* The parity clip comes back byte for byte. */
    const char *path = check_data("parity-inputs/parity_clip.bvh");
    FILE *fp = fopen(path, "rb");
    CHECK(fp != NULL);
    char *orig = malloc(3 << 20);
    size_t olen = fp ? fread(orig, 1, 3 << 20, fp) : 0;
    if (fp)
        fclose(fp);
    CHECK(parse_n(&a, orig, olen, NULL, &err) == 0);
    char *text;
    size_t len;
    CHECK(pg_bvh_write_format(&a, &text, &len, &err) == 0);
    CHECK(len == olen && memcmp(text, orig, len) == 0);
    CHECK(parse_n(&b, text, len, NULL, &err) == 0);
    CHECK(same_hierarchy(&a, &b));
    CHECK(memcmp(a.motion, b.motion, a.nframes * a.nchannels * sizeof(double)) == 0);
    pg_bvh_free(&b);
    free(text);
    free(orig);

    /* Through a file. */
    char out[512];
    snprintf(out, sizeof out, "%s/rt.bvh", check_tmpdir());
    CHECK(pg_bvh_write(&a, out, &err) == 0);
    CHECK(pg_bvh_read(&b, out, NULL, &err) == 0 && same_hierarchy(&a, &b));
    pg_bvh_free(&b);

    /* Arbitrary doubles: 17 digits give them back exactly; a second write
     * of a file we wrote is byte-identical at every precision. */
    uint64_t s = 99;
    for (size_t i = 0; i < a.nframes * a.nchannels; i++) {
        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
        a.motion[i] = ((double)(s >> 11) / 9007199254740992.0 - 0.5) * pow(10, (double)((s >> 3) % 12) - 4);
    }
    int digits[4] = {17, 9, 6, 3};
    for (int d = 0; d < 4; d++) {
        char *t1, *t2;
        size_t l1, l2;
        CHECK(pg_bvh_write_format_digits(&a, digits[d], &t1, &l1, &err) == 0);
        CHECK(parse_n(&b, t1, l1, NULL, &err) == 0 && same_hierarchy(&a, &b));
        if (digits[d] == 17)
            CHECK(memcmp(a.motion, b.motion, a.nframes * a.nchannels * sizeof(double)) == 0);
        CHECK(pg_bvh_write_format_digits(&b, digits[d], &t2, &l2, &err) == 0);
        CHECK(l1 == l2 && memcmp(t1, t2, l1) == 0);
        pg_bvh_free(&b);
        free(t1);
        free(t2);
    }
    /* The small file (two roots, 3-channel joints, names with blanks). */
    pg_bvh c;
    CHECK(parse_s(&c, small_bvh, NULL, &err) == 0);
    CHECK(pg_bvh_write_format(&c, &text, &len, &err) == 0);
    CHECK(parse_n(&b, text, len, NULL, &err) == 0 && same_hierarchy(&b, &c));
    CHECK(memcmp(b.motion, c.motion, c.nframes * c.nchannels * sizeof(double)) == 0);
    CHECK(strstr(text, "ROOT prop\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n}\nMOTION\nFrames: 2\nFrame Time: 0.00834202\n1 2 3 4 5"));
    CHECK(strstr(text, "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 100 4.44089e-16\n\t\t}\n"));
    CHECK(strstr(text, "\n-0 0.5 5 100 4.44089e-16 -0.0015 2 0 0 0 0 0 0 0 1\n"));
    pg_bvh_free(&b);
    free(text);

    /* Writer errors. */
    c.motion[3] = NAN;
    CHECK(pg_bvh_write_format(&c, &text, &len, &err) != 0 && strstr(err.msg, "value 4 of frame 1 is not finite"));
    c.motion[3] = 0;
    c.joints[2].parent = 5;
    CHECK(pg_bvh_write_format(&c, &text, &len, &err) != 0 && strstr(err.msg, "pre-order"));
    c.joints[2].parent = 1;
    c.nchannels++;
    CHECK(pg_bvh_write_format(&c, &text, &len, &err) != 0 && strstr(err.msg, "nchannels"));
    c.nchannels--;
    CHECK(pg_bvh_write(&c, "/nonexistent-dir/x.bvh", &err) != 0 && strstr(err.msg, "x.bvh"));
    pg_bvh_free(&c);
    pg_bvh_free(&a);
}

static void test_synth(void)
{
    pg_bvh skel, a, b;
    pg_err err = {0};
    CHECK(pg_bvh_read(&skel, check_data("samples/genea2023_skeleton.bvh"), NULL, &err) == 0);
    CHECK(pg_bvh_synth_genea(&a, &skel, 1800, 7, &err) == 0);
    CHECK(a.nframes == 1800 && a.njoints == skel.njoints && a.frame_time == 0.0333333);
    CHECK(pg_bvh_synth_genea(&b, &skel, 1800, 7, &err) == 0);
    CHECK(memcmp(a.motion, b.motion, 1800 * a.nchannels * sizeof(double)) == 0);
    pg_bvh_free(&b);
    CHECK(pg_bvh_synth_genea(&b, &skel, 1800, 8, &err) == 0);
    CHECK(memcmp(a.motion, b.motion, 1800 * a.nchannels * sizeof(double)) != 0);
    pg_bvh_free(&b);
    /* Non-root positions stay at the rest pose; rotations move smoothly. */
    long sp = pg_bvh_find(&a, "b_spine0");
    CHECK(a.motion[1799 * a.nchannels + a.joints[sp].chan_offset + 1] == 2.52216);
    double maxstep = 0, maxabs = 0;
    for (size_t f = 1; f < a.nframes; f++)
        for (size_t c = 0; c < a.nchannels; c++) {
            double d = fabs(a.motion[f * a.nchannels + c] - a.motion[(f - 1) * a.nchannels + c]);
            if (d > maxstep) maxstep = d;
            if (fabs(a.motion[f * a.nchannels + c]) > maxabs) maxabs = fabs(a.motion[f * a.nchannels + c]);
        }
    CHECK_MSG(maxstep > 0.1 && maxstep < 10 && maxabs < 200, "maxstep %g maxabs %g", maxstep, maxabs);
    /* Its %g text parses back to exactly the same values, at ~7.8 MB. */
    char *text;
    size_t len;
    CHECK(pg_bvh_write_format_digits(&a, 6, &text, &len, &err) == 0);
    CHECK(len > 7000000 && len < 9000000);
    CHECK(parse_n(&b, text, len, NULL, &err) == 0);
    CHECK(memcmp(a.motion, b.motion, 1800 * a.nchannels * sizeof(double)) == 0);
    pg_bvh_free(&b);
    free(text);
    pg_bvh_free(&a);
    /* Another skeleton (3-channel joints, no frames needed). */
    pg_bvh cmu;
    CHECK(pg_bvh_read(&cmu, check_data("samples/bvh/cmu_01_01_ZYX_120fps.bvh"), NULL, &err) == 0);
    CHECK(pg_bvh_synth_genea(&a, &cmu, 10, 1, &err) == 0 && a.nframes == 10 && a.frame_time == 0.0083333);
    pg_bvh_free(&a);
    pg_bvh_free(&cmu);
    pg_bvh_free(&skel);
}

/* ---- numbers ---------------------------------------------------------------- */

static uint64_t rnd(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

/* pg_numparse on str alone (near the end of the text: the digit-by-digit
 * path) and followed by a separator and padding (the 8-bytes-at-a-time
 * path) must agree with strtod and stop at the same place. */
static int parse_like_strtod(const char *str)
{
    char *e0;
    double a = strtod(str, &e0), b = -12345;
    size_t n = strlen(str);
    const char *e = pg_numparse(str, str + n, &b);
    if (!e || e != e0 || memcmp(&a, &b, sizeof a) != 0) {
        fprintf(stderr, "numparse '%s': %.17g, strtod %.17g\n", str, b, a);
        return 0;
    }
    char padded[160];
    if (n + 40 > sizeof padded)
        return 1;
    static const char seps[] = " \n\t\rx.e-";
    for (size_t k = 0; k < sizeof seps - 1; k++) {
        memcpy(padded, str, n);
        memset(padded + n, seps[k], 40);
        b = -12345;
        e = pg_numparse(padded, padded + n + 40, &b);
        /* What strtod reads of the padded text, when the separator cannot
         * continue the number. */
        if (strchr(" \n\tx", seps[k]) &&
            (!e || e != padded + n || memcmp(&a, &b, sizeof a) != 0)) {
            fprintf(stderr, "numparse '%s' + '%c'...: %.17g, strtod %.17g\n", str, seps[k], b, a);
            return 0;
        }
        if (!e)
            return 0;
        padded[n + 39] = 0;
        double c = strtod(padded, &e0);
        if (e != e0 || memcmp(&b, &c, sizeof c) != 0) {
            fprintf(stderr, "numparse '%s' + '%c'...: stops at %td, strtod at %td\n", str,
                    seps[k], e - padded, e0 - padded);
            return 0;
        }
    }
    return 1;
}

static void test_numparse(void)
{
    const char *fixed[] = {
        "0", "-0", "+0", "0.0", ".5", "5.", "-.5", "1e+02", "1E-2", "4.44089e-16", "-1.59028e-15",
        "0000123.4500", "9007199254740992", "9007199254740993", "9007199254740991.5",
        "123456789012345678901234567890", "0.000000000000000000000000000001234",
        "1e22", "1e23", "9e22", "1.5e37", "123e30", "1e-22", "1e-23", "2.2250738585072014e-308",
        "4.9e-324", "1e-400", "1.7976931348623157e308", "0.1", "0.3", "2.675", "1.005",
        "119.875", "0.00834202", "0.0333333", "1.0000000000000002", "0.99999999999999989",
        "7.2057594037927933e16", "1000000000000000000000000", "12345678901234567",
        "1234567890123456789", "12345678901234567890", "0.1234567890123456789",
        "8.98846567431158e307", "3.4028234663852886e38", "1.17549435e-38",
    };
    int ok = 1;
    for (size_t i = 0; i < sizeof fixed / sizeof *fixed; i++)
        ok &= parse_like_strtod(fixed[i]);
    CHECK(ok);
    double v;
    const char *s = "1e999";
    CHECK(pg_numparse(s, s + 5, &v) == s + 5 && isinf(v));
    /* Not numbers, and where a number stops. */
    const char *bad[] = {"", "-", "+", ".", "-.", "e5", "+.e1", "nan", "inf", "x1", " 1"};
    int none = 1;
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++)
        if (pg_numparse(bad[i], bad[i] + strlen(bad[i]), &v) != NULL)
            none = 0;
    CHECK(none);
    s = "0x1p3";
    CHECK(pg_numparse(s, s + 5, &v) == s + 1 && v == 0);
    s = "12e";
    CHECK(pg_numparse(s, s + 3, &v) == s + 2 && v == 12);
    s = "12e+";
    CHECK(pg_numparse(s, s + 4, &v) == s + 2 && v == 12);
    s = "1.5 2";
    CHECK(pg_numparse(s, s + 5, &v) == s + 3 && v == 1.5);
    s = "123456"; /* the end bound is respected */
    CHECK(pg_numparse(s, s + 3, &v) == s + 3 && v == 123);
    /* Random %g strings at every precision, and random bit patterns. */
    uint64_t st = 0x9e3779b97f4a7c15ULL;
    char buf[64];
    long bad_n = 0;
    for (int i = 0; i < 400000; i++) {
        uint64_t u = rnd(&st);
        double x;
        switch (i % 4) {
        case 0:
            memcpy(&x, &u, sizeof x);
            if (!isfinite(x))
                continue;
            break;
        case 1:
            x = ((double)(u >> 11) / 9007199254740992.0 - 0.5) * pow(10, (double)(rnd(&st) % 40) - 20);
            break;
        case 2:
            x = (double)((int64_t)(u % 2000001) - 1000000) / pow(10, (double)(rnd(&st) % 8));
            break;
        default:
            x = ((double)(u >> 11) / 9007199254740992.0 - 0.5) * 360;
        }
        snprintf(buf, sizeof buf, "%.*g", 1 + (int)(rnd(&st) % 17), x);
        if (!parse_like_strtod(buf) && ++bad_n > 5)
            break;
        snprintf(buf, sizeof buf, "%.*f", (int)(rnd(&st) % 12), x);
        if (strlen(buf) < 40 && !parse_like_strtod(buf) && ++bad_n > 5)
            break;
    }
    CHECK(bad_n == 0);
}

static int fmt_like_printf(double x, int digits)
{
    char a[64], b[PG_NUMFMT_MAX + 1];
    snprintf(a, sizeof a, "%.*g", digits, x);
    size_t n = pg_numparse_fmt(b, x, digits);
    if (strcmp(a, b) != 0 || n != strlen(a)) {
        fprintf(stderr, "numfmt %.17g at %d digits: '%s', printf '%s'\n", x, digits, b, a);
        return 0;
    }
    return 1;
}

static void test_numfmt(void)
{
    const double fixed[] = {
        0.0, -0.0, 1, -1, 0.5, 0.1, 0.0001, 0.00001, 0.000123456789, 1e-5, 9.9999999995,
        9.99999999949, 99999.95, 999999.5, 1e15, 1e16, 1e17, 1e21, 1e22, 1e23, 123456789012.0,
        2.5, 3.5, 0.125, 1.0 / 3, 2.0 / 3, 4.44089e-16, -1.59028e-15, 91.5, 2.52216, -37.2998,
        DBL_MAX, -DBL_MAX, DBL_MIN, 1e-310, 4.9e-324, 1e300, 1e-300, 9007199254740993.0,
        0.0333333, 1.0 / 30, 119.875, 5e-324, 1.5, 0.05, 0.15, 0.25, 0.35, 1e100,
        INFINITY, -INFINITY, NAN,
    };
    int ok = 1;
    for (size_t i = 0; i < sizeof fixed / sizeof *fixed; i++)
        for (int d = 1; d <= 17; d++)
            ok &= fmt_like_printf(fixed[i], d);
    CHECK(ok);
    /* Ties at the printed precision (exact binary halves). */
    ok = 1;
    for (int i = 0; i < 2000; i++)
        for (int d = 1; d <= 6; d++)
            ok &= fmt_like_printf((double)i + 0.5, d) & fmt_like_printf((double)i / 8, d);
    CHECK(ok);
    uint64_t st = 0x1234567ULL;
    long bad_n = 0;
    for (int i = 0; i < 400000 && bad_n <= 5; i++) {
        uint64_t u = rnd(&st);
        double x;
        if (i % 2 == 0) {
            memcpy(&x, &u, sizeof x);
            if (!isfinite(x))
                continue;
        } else {
            x = ((double)(u >> 11) / 9007199254740992.0 - 0.5) * pow(10, (double)(rnd(&st) % 40) - 20);
        }
        if (!fmt_like_printf(x, 1 + (int)(rnd(&st) % 17)))
            bad_n++;
    }
    CHECK(bad_n == 0);
    char b[PG_NUMFMT_MAX + 1];
    CHECK(pg_numparse_fmt(b, 1.0, 0) == 1 && strcmp(b, "1") == 0); /* digits clamped */
    CHECK(pg_numparse_fmt(b, 1.0 / 3, 99) == 19 && strcmp(b, "0.33333333333333331") == 0);
}

/* A real joint named like a generated End Site name (Spine_Nub beside
 * Spine's End Site, in either order): the joint keeps its name, the End
 * Site gets the first free suffix, and lookups find the joint. */
static void test_end_site_names(void)
{
    static const char *const texts[2] = {
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation "
        "Xrotation Yrotation\nJOINT Spine\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
        "End Site\n{\nOFFSET 0 5 0\n}\nJOINT Spine_Nub\n{\nOFFSET 1 1 1\nCHANNELS 3 Zrotation Xrotation "
        "Yrotation\nEnd Site\n{\nOFFSET 0 3 0\n}\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n"
        "0 90 0 0 0 0 10 20 30 1 2 3\n",
        /* the joint first, then the End Site, and a joint already named _1 */
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n"
        "JOINT Spine_Nub\n{\nOFFSET 1 1 1\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
        "JOINT Spine_Nub_1\n{\nOFFSET 1 1 1\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
        "JOINT Spine\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
        "End Site\n{\nOFFSET 0 5 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n"
        "0 0 0 0 0 0 0 0 0 0 0 0\n",
    };
    static const char *const end_name[2] = {"Spine_Nub_1", "Spine_Nub_2"};
    for (int k = 0; k < 2; k++) {
        pg_bvh b;
        pg_err err = {0};
        CHECK_MSG(parse_s(&b, texts[k], NULL, &err) == 0, "case %d: %s", k, err.msg);
        long j = pg_bvh_find(&b, "Spine_Nub");
        CHECK_MSG(j >= 0 && !b.joints[j].is_end_site, "case %d: Spine_Nub is joint %ld", k, j);
        long e = pg_bvh_find(&b, end_name[k]);
        CHECK_MSG(e >= 0 && b.joints[e].is_end_site && strcmp(b.joints[b.joints[e].parent].name, "Spine") == 0,
                  "case %d: %s is %ld", k, end_name[k], e);
        for (size_t x = 0; x < b.njoints; x++) /* every name unique */
            for (size_t y = x + 1; y < b.njoints; y++)
                CHECK_MSG(strcmp(b.joints[x].name, b.joints[y].name) != 0, "case %d: '%s' twice", k,
                          b.joints[x].name);
        pg_bvh_free(&b);
    }
}

int main(void)
{
    test_small_layout();
    test_crlf_tabs();
    test_samples();
    test_frame_counts();
    test_errors();
    test_bounds();
    test_truncation_and_noise();
    test_roundtrip();
    test_synth();
    test_numparse();
    test_numfmt();
    test_end_site_names();
    return check_report("test_bvh");
}
