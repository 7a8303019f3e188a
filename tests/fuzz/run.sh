#!/usr/bin/env bash
# Fuzz the configuration reader, the particle CSV reader and the readers of
# checkpoints and snapshots with libFuzzer under AddressSanitizer and
# UndefinedBehaviorSanitizer.
#
#   tests/fuzz/run.sh [SECONDS] [TARGET...]     (default 60 s each, targets config csv log checkpoint, side by side)
#
# Needs clang with libFuzzer and OpenMP (Debian: clang libomp-dev). Each target starts from its seed
# corpus (tests/fuzz/corpus_TARGET: copied from configs/ and tests/data/bad/; for
# checkpoint, a real checkpoint and snapshot of a 12-grain run, fuzz_checkpoint.c)
# and works in build-fuzz/; a crash leaves crash-* there: copy it into
# tests/fuzz/regressions/TARGET/ so that `meson test` replays it from then on.
set -u
cd "$(dirname "$0")/../.."
secs=${1:-60}
[ $# -gt 0 ] && shift
targets=${*:-config csv log checkpoint}
out=build-fuzz
mkdir -p "$out"
cflags="-std=c99 -D_POSIX_C_SOURCE=200809L -g -O1 -fno-omit-frame-pointer -fopenmp -Iinclude -I$out"
sanitize="-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined"
printf '#define DEM2D_VERSION "fuzz"\n' > "$out/dem2d_version.h"
libs="$(pkg-config --cflags --libs gsl hdf5 inih) -lm"
# the x86-64 kernel sets with their own flags, as src/meson.build builds them
kobjs="" kdefs=""
if [ "$(uname -m)" = x86_64 ]; then
    for k in "avx2:-mavx2 -mfma" "avx512:-mavx512f -mavx2 -mfma"; do
        name=${k%%:*}
        clang $cflags -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined ${k#*:} \
            -c "src/physics/kernels_$name.c" -o "$out/kernels_$name.o" || exit 1
        kobjs="$kobjs $out/kernels_$name.o"
        kdefs="$kdefs -DDEM2D_KERNEL_$(echo "$name" | tr a-z A-Z)"
    done
fi
for t in $targets; do
    clang $cflags $kdefs $sanitize -o "$out/fuzz_$t" "tests/fuzz/fuzz_$t.c" \
        $(find src -name "*.c" ! -name main.c ! -name kernels_avx2.c ! -name kernels_avx512.c | sort) $kobjs $libs ||
        exit 1
    mkdir -p "$out/corpus_$t"
    cp "tests/fuzz/corpus_$t"/* "$out/corpus_$t"/
done
# the targets side by side, one core each
for t in $targets; do
    echo "fuzz_$t: $secs s"
    # checkpoint: the inputs reach libhdf5, which asks malloc for the sizes a crafted file states (let such
    # a malloc fail, as it does outside the sanitizer: memory really used still counts against rss_limit_mb)
    # and leaks some of its own allocations when it gives up (lsan.supp names its functions: its frames,
    # built without frame pointers, need the slow unwinder)
    asan=fast_unwind_on_malloc=1
    limits="-rss_limit_mb=2048"
    if [ "$t" = checkpoint ]; then
        asan=fast_unwind_on_malloc=0:allocator_may_return_null=1
        limits="$limits -malloc_limit_mb=1048576"
    fi
    (cd "$out" && ASAN_OPTIONS=$asan LSAN_OPTIONS=suppressions=../tests/fuzz/lsan.supp \
        exec ./"fuzz_$t" -max_total_time="$secs" -timeout=10 $limits -print_final_stats=1 \
        "corpus_$t" > "fuzz_$t.log" 2>&1) &
done
status=0
for t in $targets; do
    wait -n || status=1
done
for t in $targets; do
    echo "fuzz_$t:"
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb|stat::new_units_added" "$out/fuzz_$t.log" || true
    if ls "$out"/crash-* "$out"/timeout-* "$out"/leak-* > /dev/null 2>&1; then
        status=1
    fi
done
[ $status -eq 0 ] || { echo "a target crashed, hung or leaked: see $out/fuzz_*.log and $out/crash-*"; exit 1; }
