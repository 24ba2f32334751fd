# libFuzzer targets: CC=clang meson setup BUILD -Dfuzz=enabled; then
# `meson compile -C BUILD fuzz-NAME` runs one for $FUZZ_SECONDS (default 60)
# and fails on any finding (tests/fuzz/run-fuzz.sh). Off by default.
fuzz_opt = get_option('fuzz').require(cc.get_id() == 'clang',
  error_message : 'the fuzz targets need CC=clang (libFuzzer)')
if fuzz_opt.disabled()
  subdir_done()
endif

# The library and the CLI sources again, instrumented for coverage and
# checked by ASan + UBSan (UB is fatal: -fno-sanitize-recover).
fuzz_sanitize = ['-fsanitize=address,undefined', '-fno-sanitize-recover=undefined',
                 '-fno-omit-frame-pointer', '-g']
# FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION (the usual name): png_io.c skips
# CRC checks then, so mutated files reach the decoder.
fuzz_c_args = fuzz_sanitize + ['-fsanitize=fuzzer-no-link', '-DFUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION']
fuzz_link_args = ['-fsanitize=fuzzer,address,undefined']
fuzz_lib = static_library('epirect_fuzz', epr_sources,
  include_directories : [inc, src_inc], dependencies : m_dep, c_args : fuzz_c_args)

# One line per target: name, sources, needs the CLI's image libraries.
fuzz_targets = [
  ['remap',       ['fuzz_remap.c'],       false],
  ['fundamental', ['fuzz_fundamental.c'], false],
  ['rectify',     ['fuzz_rectify.c'],     false],
]
if png_dep.found()
  fuzz_cli_src = files('../../tools/cli.c', '../../tools/cli_args.c', '../../tools/png_io.c')
  if jpeg_dep.found()
    fuzz_cli_src += files('../../tools/jpeg_io.c')
  endif
  fuzz_targets += [
    ['matches', ['fuzz_matches.c'], true],
    ['png',     ['fuzz_png.c'],     true],
  ]
  if jpeg_dep.found()
    fuzz_targets += [['jpeg', ['fuzz_jpeg.c'], true]]
  endif
  if yaml_dep.found()
    fuzz_cli_src += files('../../tools/calib_io.c')
    fuzz_targets += [['calib', ['fuzz_calib.c'], true]]
  endif
endif

fuzz_run = find_program('run-fuzz.sh')
fuzz_corpus = find_program('make-corpus.py')
fuzz_exes = []
# make-corpus.py uses the CLI (when built) for JPEG seeds.
fuzz_cli_exe = png_dep.found() ? [epirect_exe] : []
foreach t : fuzz_targets
  srcs = t[1]
  deps = [m_dep]
  args = fuzz_c_args
  if t[2]
    srcs += fuzz_cli_src
    deps += cli_image_deps
    args += cli_c_args
  endif
  exe = executable('fuzz_' + t[0], srcs,
    include_directories : [inc, src_inc, include_directories('../../tools')],
    link_with : fuzz_lib, dependencies : deps, c_args : args, link_args : fuzz_link_args)
  fuzz_exes += exe
  run_target('fuzz-' + t[0],
    command : [fuzz_run, t[0], exe, fuzz_corpus, meson.current_build_dir()] + fuzz_cli_exe)
endforeach
