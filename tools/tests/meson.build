# End-to-end tests of the epirect tool, run by `meson test` on the host.
# pngtool: a helper that measures PSNR, compares images, writes test PNGs
# with libpng directly and drives the match parser.
pngtool = executable('pngtool', 'pngtool.c', cli_support_src,
  include_directories : include_directories('..'),
  c_args : cli_c_args,
  dependencies : [epirect_dep, m_dep] + cli_image_deps)

cli_test_sh = find_program('test_cli.sh')
foreach group : ['basics', 'roundtrip', 'formats', 'badinput', 'matches', 'rectify', 'rectify_bad', 'failjson']
  test('cli_' + group, cli_test_sh,
    args : [group, epirect_exe.full_path(), pngtool.full_path()],
    depends : [epirect_exe, pngtool], timeout : 120, suite : 'cli')
endforeach
test('cli_fundamental', find_program('test_cli_fundamental.sh'), args : [epirect_exe.full_path()], depends : [epirect_exe], timeout : 120, suite : 'cli')
test('cli_match', find_program('test_cli_match.sh'), args : [epirect_exe.full_path()], depends : [epirect_exe], timeout : 120, suite : 'cli')
graytest = executable('graytest', 'graytest.c', '../cli_gray.c', include_directories : include_directories('..'))
test('cli_gray', graytest, suite : 'cli')
test('cli_threads', find_program('test_cli_threads.sh'), args : [epirect_exe.full_path()], depends : [epirect_exe], timeout : 240, suite : 'cli')
test('cli_jpeg', find_program('test_cli_jpeg.sh'), args : [epirect_exe.full_path(), pngtool.full_path(), jpeg_dep.found() ? 'jpeg' : 'nojpeg'], depends : [epirect_exe, pngtool], timeout : 120, suite : 'cli')
test('cli_outputs', find_program('test_cli_outputs.sh'), args : [epirect_exe.full_path()], depends : [epirect_exe], timeout : 120, suite : 'cli')

# Calibration files (tools/calib_io.c): calibtool prints what the reader got
# and fuzzes it; the script writes the files (and, if python3 has cv2, one
# through cv2.FileStorage).
calibtool = executable('calibtool', 'calibtool.c', cli_support_src,
  include_directories : include_directories('..'),
  c_args : cli_c_args,
  dependencies : [epirect_dep, m_dep] + cli_image_deps)
test('cli_calib', find_program('test_cli_calib.sh'), args : [calibtool.full_path(), yaml_dep.found() ? 'yaml' : 'noyaml', epirect_exe.full_path()], depends : [calibtool, epirect_exe], timeout : 300, suite : 'cli')
test('cli_undistort', find_program('test_cli_undistort.sh'), args : [epirect_exe.full_path(), pngtool.full_path(), yaml_dep.found() ? 'yaml' : 'noyaml'], depends : [epirect_exe, pngtool], timeout : 120, suite : 'cli')
# Bad inputs across the readers, arguments and outputs (the README's table):
# every one must exit 1 or 2 with a message, none 0 or by a signal.
test('cli_bad_inputs', find_program('bad_inputs.sh'), args : [epirect_exe.full_path()], depends : [epirect_exe], timeout : 120, suite : 'cli')
