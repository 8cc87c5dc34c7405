/* pg_zip: see pg_zip.h. Archives over 4 GiB or 65535 members are refused
 * rather than written with ZIP64 records. */
#include "util/pg_zip.h"
#include "util/pg_file.h"

#include <stdlib.h>
#include <string.h>

uint32_t pg_zip_crc32(const void *data, size_t len)
{
    /* Bytewise CRC-32 (IEEE); a table would be faster, but archives are
     * written once per export and the computation is not the bottleneck. */
    const unsigned char *p = data;
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < len; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

void pg_zip_init(pg_zip *z) { memset(z, 0, sizeof *z); }

void pg_zip_free(pg_zip *z)
{
    for (size_t i = 0; i < z->nentries; i++)
        free(z->entries[i].name);
    free(z->entries);
    free(z->buf);
    memset(z, 0, sizeof *z);
}

static int reserve(pg_zip *z, size_t more, pg_err *err)
{
    if (z->len + more <= z->cap)
        return 0;
    size_t cap = z->cap ? z->cap : 1 << 16;
    while (cap < z->len + more)
        cap *= 2;
    unsigned char *b = realloc(z->buf, cap);
    if (!b)
        return pg_err_fail(err, "out of memory building a zip archive");
    z->buf = b;
    z->cap = cap;
    return 0;
}

static void put16(pg_zip *z, unsigned v)
{
    z->buf[z->len++] = (unsigned char)(v & 0xff);
    z->buf[z->len++] = (unsigned char)((v >> 8) & 0xff);
}

static void put32(pg_zip *z, uint32_t v)
{
    put16(z, v & 0xffff);
    put16(z, v >> 16);
}

static void putn(pg_zip *z, const void *d, size_t n)
{
    if (n)
        memcpy(z->buf + z->len, d, n);
    z->len += n;
}

int pg_zip_add(pg_zip *z, const char *name, const void *data, size_t size, pg_err *err)
{
    size_t nl = strlen(name);
    if (size > 0xfffffffful || z->len + size > 0xfffffffful || z->nentries >= 0xffff)
        return pg_err_fail(err, "zip member %s: archive would exceed 4 GiB or 65535 members", name);
    pg_zip_entry *ne = realloc(z->entries, (z->nentries + 1) * sizeof *ne);
    if (!ne)
        return pg_err_fail(err, "out of memory");
    z->entries = ne;
    if (reserve(z, 30 + nl + size, err) != 0)
        return -1;
    pg_zip_entry *e = &z->entries[z->nentries];
    e->name = strdup(name);
    if (!e->name)
        return pg_err_fail(err, "out of memory");
    z->nentries++;
    e->crc = pg_zip_crc32(data, size);
    e->size = size;
    e->offset = z->len;
    put32(z, 0x04034b50);
    put16(z, 20);   /* version needed */
    put16(z, 0);    /* flags */
    put16(z, 0);    /* stored */
    put16(z, 0);    /* time */
    put16(z, 0x21); /* date: 1980-01-01, fixed so archives are reproducible */
    put32(z, e->crc);
    put32(z, (uint32_t)size);
    put32(z, (uint32_t)size);
    put16(z, (unsigned)nl);
    put16(z, 0);
    putn(z, name, nl);
    putn(z, data, size);
    return 0;
}

int pg_zip_finish(pg_zip *z, const char *path, pg_err *err)
{
    size_t cd_start = z->len, need = 22;
    for (size_t i = 0; i < z->nentries; i++)
        need += 46 + strlen(z->entries[i].name);
    if (reserve(z, need, err) != 0)
        return -1;
    for (size_t i = 0; i < z->nentries; i++) {
        pg_zip_entry *e = &z->entries[i];
        size_t nl = strlen(e->name);
        put32(z, 0x02014b50);
        put16(z, 20);
        put16(z, 20);
        put16(z, 0);
        put16(z, 0);
        put16(z, 0);
        put16(z, 0x21);
        put32(z, e->crc);
        put32(z, (uint32_t)e->size);
        put32(z, (uint32_t)e->size);
        put16(z, (unsigned)nl);
        put16(z, 0);
        put16(z, 0);
        put16(z, 0);
        put16(z, 0);
        put32(z, 0);
        put32(z, (uint32_t)e->offset);
        putn(z, e->name, nl);
    }
    size_t cd_size = z->len - cd_start;
    put32(z, 0x06054b50);
    put16(z, 0);
    put16(z, 0);
    put16(z, (unsigned)z->nentries);
    put16(z, (unsigned)z->nentries);
    put32(z, (uint32_t)cd_size);
    put32(z, (uint32_t)cd_start);
    put16(z, 0);
    return pg_file_write_atomic(path, z->buf, z->len, err);
}

static uint32_t rd16(const unsigned char *p) { return (uint32_t)p[0] | ((uint32_t)p[1] << 8); }
static uint32_t rd32(const unsigned char *p) { return rd16(p) | (rd16(p + 2) << 16); }

int pg_zip_find(const void *buf, size_t len, const char *member, const void **data,
                size_t *size, const char *name, pg_err *err)
{
    const unsigned char *b = buf;
    if (len < 22)
        return pg_err_fail(err, "%s: too short to be a zip archive", name);
    /* The end record is within the last 22 + 65535 bytes. */
    size_t lo = len > 22 + 65535 ? len - 22 - 65535 : 0, eocd = (size_t)-1;
    for (size_t i = len - 22 + 1; i-- > lo;)
        if (rd32(b + i) == 0x06054b50) {
            eocd = i;
            break;
        }
    if (eocd == (size_t)-1)
        return pg_err_fail(err, "%s: not a zip archive (no end of central directory)", name);
    size_t count = rd16(b + eocd + 10), cd = rd32(b + eocd + 16);
    size_t ml = strlen(member);
    for (size_t k = 0; k < count; k++) {
        if (cd + 46 > len || rd32(b + cd) != 0x02014b50)
            return pg_err_fail(err, "%s: damaged zip central directory", name);
        size_t method = rd16(b + cd + 10), csize = rd32(b + cd + 20), usize = rd32(b + cd + 24);
        size_t nl = rd16(b + cd + 28), xl = rd16(b + cd + 30), cl = rd16(b + cd + 32);
        size_t off = rd32(b + cd + 42);
        if (cd + 46 + nl > len)
            return pg_err_fail(err, "%s: damaged zip central directory", name);
        if (nl == ml && memcmp(b + cd + 46, member, ml) == 0) {
            if (method != 0 || csize != usize)
                return pg_err_fail(err, "%s: member %s is compressed; only stored members are read",
                               name, member);
            if (off + 30 > len || rd32(b + off) != 0x04034b50)
                return pg_err_fail(err, "%s: damaged local header of %s", name, member);
            size_t start = off + 30 + rd16(b + off + 26) + rd16(b + off + 28);
            if (start > len || usize > len - start)
                return pg_err_fail(err, "%s: member %s runs past the end of the file", name, member);
            *data = b + start;
            *size = usize;
            return 0;
        }
        cd += 46 + nl + xl + cl;
    }
    return 1;
}
