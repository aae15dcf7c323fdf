/* Host test of the C ABI (lense.h), built with gcc against the staticlib by run.sh.
 * It does what the Rust firmware example does, through C: teaches the example's views
 * (firmware-example/data, SIMULATED Restaurant set) four per category, recognises the
 * held-out ones and compares the answers with data/host_answers.txt (what `lense recognize`
 * answers), checks its saved image is byte for byte data/host_taught.lense (what
 * `lense memory export` writes), reloads it, and checks a corrupted image and bad arguments
 * are refused with their codes. Exits 0 only when every check passed; built with
 * -DLENSE_FAIL_CHECK one check expects a wrong answer, so it must exit 1. */
#include "lense.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

static void check(const char *what, int passed) {
    printf("[%s] %s\n", passed ? "ok" : "FAIL", what);
    if (!passed) failures++;
}

static size_t read_file(const char *path, uint8_t *buf, size_t cap) {
    FILE *f = fopen(path, "rb");
    if (!f) { fprintf(stderr, "%s: cannot open\n", path); exit(2); }
    size_t n = fread(buf, 1, cap, f);
    fclose(f);
    return n;
}

/* View `name` (x, y, z f32 LE then r, g, b per 15-byte point) as x, y, z floats. */
static size_t read_view(const char *dir, const char *name, float *xyz) {
    static uint8_t raw[LENSE_MAX_POINTS * 15 + 1];
    char path[512];
    snprintf(path, sizeof path, "%s/%s.bin", dir, name);
    size_t len = read_file(path, raw, sizeof raw);
    size_t n = len / 15;
    for (size_t i = 0; i < n; i++) memcpy(&xyz[3 * i], &raw[15 * i], 12);
    return n;
}

int main(int argc, char **argv) {
    const char *dir = argc > 1 ? argv[1] : "firmware-example/data";
    static const char *categories[3] = {"bowl", "milk", "mug"};
    static float xyz[3 * LENSE_MAX_POINTS];
    static uint8_t image[128 * 1024], host_image[128 * 1024];
    char name[64], label[LENSE_NAME_BYTES + 1], expected[3 * 7][LENSE_NAME_BYTES + 1];
    memset(expected, 0, sizeof expected);

    size_t size = lense_agent_size();
    uint8_t *memory = malloc(size); /* the C side's memory; the library never allocates */
    lense_agent *agent = NULL;
    check("init refuses too little memory", lense_agent_init(memory, 1000, &agent) == LENSE_E_BUFFER);
    check("init over caller memory", lense_agent_init(memory, size, &agent) == LENSE_OK);
    printf("  agent memory: %zu bytes\n", size);

    for (int c = 0; c < 3; c++)
        for (int i = 0; i < 4; i++) {
            snprintf(name, sizeof name, "%s_%d", categories[c], i);
            size_t n = read_view(dir, name, xyz);
            if (lense_teach(agent, categories[c], xyz, n) != LENSE_OK) check(name, 0);
        }
    check("taught 3 categories x 4 views", failures == 0);

    char answers_path[512];
    snprintf(answers_path, sizeof answers_path, "%s/host_answers.txt", dir);
    FILE *f = fopen(answers_path, "r");
    int index, compared = 0, same = 1;
    char host[LENSE_NAME_BYTES + 1];
    while (f && fscanf(f, "%d %16s", &index, host) == 2) {
        if (index < 0 || index >= 21) break;
        snprintf(name, sizeof name, "%s_%d", categories[index / 7], index % 7);
        size_t n = read_view(dir, name, xyz);
        uint32_t votes = 0;
        int rc = lense_recognize(agent, xyz, n, label, sizeof label, &votes);
        printf("  held-out view %d (%zu points): %s (votes %u; host: %s)\n", index, n, label, votes, host);
#ifdef LENSE_FAIL_CHECK
        if (compared == 0) strcpy(host, "not-a-bowl");
#endif
        same &= rc == LENSE_OK && strcmp(label, host) == 0;
        strcpy(expected[index], label);
        compared++;
    }
    if (f) fclose(f);
    check("every held-out view answered as the host answers", same && compared == 9);

    size_t written = 0;
    check("save refuses a small buffer", lense_save(agent, image, 100, &written) == LENSE_E_BUFFER);
    check("saved", lense_save(agent, image, sizeof image, &written) == LENSE_OK);
    char host_path[512];
    snprintf(host_path, sizeof host_path, "%s/host_taught.lense", dir);
    size_t host_len = read_file(host_path, host_image, sizeof host_image);
    printf("  saved image: %zu bytes\n", written);
    check("the saved image is byte for byte the host's", written == host_len && memcmp(image, host_image, written) == 0);

    lense_agent *fresh = NULL;
    uint8_t *memory2 = malloc(size);
    check("a second agent", lense_agent_init(memory2, size, &fresh) == LENSE_OK);
    check("loads the image", lense_load(fresh, image, written) == LENSE_OK);
    int reloaded_same = 1;
    for (int i = 0; i < 21; i++) {
        if (i % 7 < 4) continue;
        snprintf(name, sizeof name, "%s_%d", categories[i / 7], i % 7);
        size_t n = read_view(dir, name, xyz);
        reloaded_same &= lense_recognize(fresh, xyz, n, label, sizeof label, NULL) == LENSE_OK && strcmp(label, expected[i]) == 0;
    }
    check("the reloaded agent answers the same", reloaded_same);

    image[40] ^= 1;
    check("a corrupted image is refused", lense_load(fresh, image, written) == LENSE_E_IMAGE);
    check("a null view is refused", lense_recognize(fresh, NULL, 10, label, sizeof label, NULL) == LENSE_E_ARGUMENT);
    check("a view over the capacity is refused", lense_teach(fresh, "mug", xyz, LENSE_MAX_POINTS + 1) == LENSE_E_CAPACITY);
    check("a small label buffer is refused", lense_recognize(fresh, xyz, 100, label, 2, NULL) == LENSE_E_BUFFER);
    check("an empty name is refused", lense_teach(fresh, "", xyz, 100) == LENSE_E_NAME);

    free(memory);
    free(memory2);
    printf("%s\n", failures == 0 ? "all checks passed" : "SOME CHECKS FAILED");
    return failures == 0 ? 0 : 1;
}
