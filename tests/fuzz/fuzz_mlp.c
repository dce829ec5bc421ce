/* fuzz_mlp.c — MLP weights files (skin_mlp_parse) on arbitrary bytes. The file ends in a
 * CRC-32 of what precedes it; the target writes the right one over the last four bytes of
 * every input, so the fuzzer reaches what is checked after the checksum (which is only
 * compared, then: the replay and CLI corpus keep a bad-checksum file). An
 * accepted network is evaluated across and beyond the Lab gamut. */
#include "fuzz.h"
#include "skin/mlp.h"

static uint32_t fuzz_crc32(const uint8_t *p, size_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
        crc ^= p[i];
        for (int k = 0; k < 8; ++k)
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t *copy = malloc(size + 1);
    if (!copy)
        return 0;
    memcpy(copy, data, size);
    if (size >= 4) {
        uint32_t crc = fuzz_crc32(copy, size - 4);
        memcpy(copy + size - 4, &crc, 4);
    }
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    skin_mlp_t mlp;
    if (skin_mlp_parse(&ctx, "fuzz.bin", copy, size, &mlp) == SKIN_OK) {
        for (int i = -1; i <= 5; ++i) {
            double lab[3] = {i * 25.0, (i - 2) * 30.0, (2 - i) * 30.0}, coef[3];
            skin_mlp_predict(&mlp, lab, coef);
        }
        skin_mlp_destroy(&mlp);
    } else if (ctx.message[0] == '\0' || strchr(ctx.message, '\n')) {
        abort();
    }
    free(copy);
    return 0;
}
