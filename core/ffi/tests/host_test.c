/* Host test of the C ABI (lense.h), built with gcc against the staticlib by run.sh.
 * It does what the Rust firmware example does, through C: teaches the example's views
 * (firmware-example/data, SIMULATED Restaurant set) four per category, recognises the
 * held-out ones and compares the answers with data/host_answers.txt (what `lense recognize`
 * answers), checks the descriptors lense_esf, lense_good and lense_vfh compute are what
 * the agent stored for the first view it was taught, checks its saved image is byte for byte
 * data/host_taught_f32.lense (what `lense memory export` writes), reloads it, and checks a
 * corrupted image and bad arguments are refused with their codes. Exits 0 only when every check passed; built with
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

/* View `name` (x, y, z f32 LE then r, g, b per 15-byte point) as points. */
static size_t read_view(const char *dir, const char *name, lense_point *points) {
    static uint8_t raw[LENSE_MAX_POINTS * 15 + 1];
    char path[512];
    snprintf(path, sizeof path, "%s/%s.bin", dir, name);
    size_t len = read_file(path, raw, sizeof raw);
    size_t n = len / 15;
    for (size_t i = 0; i < n; i++) {
        memcpy(&points[i].x, &raw[15 * i], 12);
        points[i].r = raw[15 * i + 12];
        points[i].g = raw[15 * i + 13];
        points[i].b = raw[15 * i + 14];
    }
    return n;
}

/* Whether descriptor `d` of `len` floats is the first instance at `stored`. */
static int same_floats(const float *d, const float *stored, size_t len) {
    return memcmp(d, stored, len * sizeof(float)) == 0;
}

int main(int argc, char **argv) {
    const char *dir = argc > 1 ? argv[1] : "firmware-example/data";
    static const char *categories[3] = {"bowl", "milk", "mug"};
    static lense_point xyz[LENSE_MAX_POINTS + 1];
    static float desc[LENSE_ESF_LEN];
    static uint8_t image[128 * 1024], host_image[128 * 1024];
    char name[64], label[LENSE_NAME_BYTES + 1], expected[3 * 7][LENSE_NAME_BYTES + 1];
    memset(expected, 0, sizeof expected);

    size_t size = lense_agent_size();
    /* the C side's memory; the library never allocates */
    uint8_t *memory = malloc(size);
    float *store = malloc(LENSE_STORE_FLOATS * sizeof(float));
    float *store2 = malloc(LENSE_STORE_FLOATS * sizeof(float));
    lense_agent *agent = NULL;
    check("the store size is the header's", lense_store_floats() == LENSE_STORE_FLOATS);
    check("init refuses too little memory", lense_agent_init(memory, 1000, store, LENSE_STORE_FLOATS, &agent) == LENSE_E_BUFFER);
    check("init refuses too small a store", lense_agent_init(memory, size, store, LENSE_STORE_FLOATS - 1, &agent) == LENSE_E_BUFFER);
    check("LENSE_AGENT_BYTES suffices", lense_agent_size() <= LENSE_AGENT_BYTES);
    check("init refuses a misaligned store", lense_agent_init(memory, size, (float *)((char *)store + 1), LENSE_STORE_FLOATS, &agent) == LENSE_E_ARGUMENT);
    check("init refuses a null store", lense_agent_init(memory, size, NULL, LENSE_STORE_FLOATS, &agent) == LENSE_E_ARGUMENT);
    check("init over caller memory", lense_agent_init(memory, size, store, LENSE_STORE_FLOATS, &agent) == LENSE_OK);
    printf("  agent memory: %zu bytes, store: %d floats\n", size, LENSE_STORE_FLOATS);

    for (int c = 0; c < 3; c++)
        for (int i = 0; i < 4; i++) {
            snprintf(name, sizeof name, "%s_%d", categories[c], i);
            size_t n = read_view(dir, name, xyz);
            if (lense_teach(agent, categories[c], xyz, n) != LENSE_OK) check(name, 0);
        }
    check("taught 3 categories x 4 views", failures == 0);

    /* The descriptors of the first taught view (bowl_0) are the first instance of each
     * member in the store (ESF's part, then GOOD's, then VFH's). */
    size_t n0 = read_view(dir, "bowl_0", xyz);
    const float *esf0 = store, *good0 = store + LENSE_CAPACITY * LENSE_ESF_LEN;
    const float *vfh0 = good0 + LENSE_CAPACITY * LENSE_GOOD_LEN;
    check("lense_esf returns its length", lense_esf(agent, xyz, n0, desc, LENSE_ESF_LEN) == LENSE_ESF_LEN);
    check("ESF of a view is what the agent stored", same_floats(desc, esf0, LENSE_ESF_LEN));
    check("lense_good returns its length", lense_good(agent, xyz, n0, desc, LENSE_ESF_LEN) == LENSE_GOOD_LEN);
    check("GOOD of a view is what the agent stored", same_floats(desc, good0, LENSE_GOOD_LEN));
    check("lense_vfh returns its length", lense_vfh(agent, xyz, n0, desc, LENSE_VFH_LEN) == LENSE_VFH_LEN);
    check("VFH of a view is what the agent stored", same_floats(desc, vfh0, LENSE_VFH_LEN));
    float sum = 0;
    for (int i = 0; i < LENSE_VFH_LEN; i++) sum += desc[i];
    printf("  VFH of bowl_0: %d floats, sum %.4f\n", LENSE_VFH_LEN, sum);
    check("a descriptor buffer one float short is refused", lense_esf(agent, xyz, n0, desc, LENSE_ESF_LEN - 1) == LENSE_E_BUFFER
          && lense_good(agent, xyz, n0, desc, LENSE_GOOD_LEN - 1) == LENSE_E_BUFFER
          && lense_vfh(agent, xyz, n0, desc, LENSE_VFH_LEN - 1) == LENSE_E_BUFFER);
    check("a null descriptor buffer is refused", lense_good(agent, xyz, n0, NULL, LENSE_GOOD_LEN) == LENSE_E_ARGUMENT);
    check("a descriptor of an empty view is refused", lense_esf(agent, xyz, 0, desc, LENSE_ESF_LEN) == LENSE_E_VIEW);
    check("a descriptor of a view over the capacity is refused", lense_vfh(agent, xyz, LENSE_MAX_POINTS + 1, desc, LENSE_VFH_LEN) == LENSE_E_CAPACITY);
    check("a descriptor of a misaligned view is refused", lense_good(agent, (const lense_point *)((const char *)xyz + 1), 10, desc, LENSE_GOOD_LEN) == LENSE_E_ARGUMENT);
    lense_point bad = xyz[0];
    xyz[0].x = 0.0f / 0.0f;
    check("a descriptor of a view with a NaN is refused", lense_good(agent, xyz, n0, desc, LENSE_GOOD_LEN) == LENSE_E_VIEW);
    xyz[0] = bad;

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
    snprintf(host_path, sizeof host_path, "%s/host_taught_f32.lense", dir);
    size_t host_len = read_file(host_path, host_image, sizeof host_image);
    printf("  saved image: %zu bytes\n", written);
    check("the saved image is byte for byte the host's", written == host_len && memcmp(image, host_image, written) == 0);

    lense_agent *fresh = NULL;
    uint8_t *memory2 = malloc(size);
    check("a second agent", lense_agent_init(memory2, size, store2, LENSE_STORE_FLOATS, &fresh) == LENSE_OK);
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
    free(store);
    free(store2);
    printf("%s\n", failures == 0 ? "all checks passed" : "SOME CHECKS FAILED");
    return failures == 0 ? 0 : 1;
}
