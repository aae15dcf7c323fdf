/* The glibc rand() reference values of core/src/glibc_rand.rs (test
 * `matches_glibc_sequences`): for each seed, the first five rand() after srand(seed) and
 * the 1001st. Build and run: see README.md. */
#include <stdio.h>
#include <stdlib.h>
#include <limits.h>

int main(void) {
    const unsigned seeds[] = {1704067200u, 0u, 1u, 42u, UINT_MAX};
    for (size_t s = 0; s < sizeof seeds / sizeof seeds[0]; s++) {
        srand(seeds[s]);
        printf("seed %u:", seeds[s]);
        for (int i = 0; i < 5; i++) printf(" %d", rand());
        for (int i = 5; i < 1000; i++) rand();
        printf(" 1001st %d\n", rand());
    }
    return 0;
}
