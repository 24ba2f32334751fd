# Cortex-M4F self-test: tests/selftest.c + start-up code + the mps2-an386
# memory map, linked with newlib's rdimon (semihosting) syscalls, which the
# cross file's c_link_args select (--specs=rdimon.specs; it must not be given
# twice). -nostartfiles: startup.c replaces rdimon's crt0.
target_ld = files('mps2-an386.ld')
target_link_args = ['-nostartfiles',
                    '-T' + meson.current_source_dir() / 'mps2-an386.ld',
                    '-Wl,--gc-sections']

selftest_elf = executable('selftest', '../selftest.c', 'startup.c', kat_sources,
  c_args : kat_args, link_args : target_link_args, link_depends : target_ld,
  include_directories : include_directories('..'),
  dependencies : epirect_dep, name_suffix : 'elf')
test('selftest', selftest_elf, timeout : 600)

# Must fail: proves a failing check becomes qemu's exit status.
selftest_fail_elf = executable('selftest_exit_status', '../selftest.c', 'startup.c', kat_sources,
  c_args : kat_args + ['-DSELFTEST_INJECT_FAILURE'], link_args : target_link_args,
  link_depends : target_ld, include_directories : include_directories('..'),
  dependencies : epirect_dep, name_suffix : 'elf')
test('selftest_exit_status', selftest_fail_elf, should_fail : true, timeout : 600)

# The DSP samplers against the portable formula, pixel by pixel (a build
# without the DSP extension has nothing to check and passes).
dsp_check_elf = executable('dsp_check', 'dsp_check.c', 'startup.c',
  link_args : target_link_args, link_depends : target_ld,
  include_directories : include_directories('../../src'),
  dependencies : epirect_dep, name_suffix : 'elf')
test('dsp_check', dsp_check_elf, timeout : 300)

# Remap instructions per output pixel (a benchmark, not a test: it needs
# qemu's -icount, see tools/bench/m4_instructions.sh).
foreach sz : [[320, 240], [640, 480]]
  executable('remap_bench_@0@x@1@'.format(sz[0], sz[1]), 'remap_bench.c', 'startup.c',
    include_directories : include_directories('../../tools/bench'),
    c_args : ['-DBW=@0@'.format(sz[0]), '-DBH=@0@'.format(sz[1])],
    link_args : target_link_args, link_depends : target_ld, dependencies : epirect_dep,
    name_suffix : 'elf')
endforeach

# Feature detection/description instructions per pixel (a benchmark, like
# remap_bench: tools/bench/m4_instructions.sh --features).
foreach sz : [[320, 240], [640, 480]]
  executable('features_bench_@0@x@1@'.format(sz[0], sz[1]), 'features_bench.c', '../kat_features.c',
    'startup.c', include_directories : include_directories('..'),
    c_args : ['-DBW=@0@'.format(sz[0]), '-DBH=@0@'.format(sz[1])],
    link_args : target_link_args, link_depends : target_ld, dependencies : epirect_dep,
    name_suffix : 'elf')
endforeach
