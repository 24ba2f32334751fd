# The host CLI (libpng for image I/O). One file per subcommand.
png_dep = dependency('libpng', required : get_option('tool'))
# libjpeg(-turbo) is optional: without it JPEG files are refused with a
# message ("built without JPEG support").
jpeg_dep = dependency('libjpeg', required : get_option('jpeg').disable_auto_if(not png_dep.found()))
# libyaml is optional: without it calibration files are refused with a message.
yaml_dep = dependency('yaml-0.1', required : get_option('yaml').disable_auto_if(not png_dep.found()))
if png_dep.found()
  cli_support_src = files('cli.c', 'cli_args.c', 'png_io.c', 'image_warp.c', 'cli_mem.c')
  cli_image_deps = [png_dep]
  if jpeg_dep.found()
    cli_support_src += files('jpeg_io.c')
    cli_image_deps += [jpeg_dep]
  endif
  cli_c_args = ['-DEPR_TOOL_JPEG=' + (jpeg_dep.found() ? '1' : '0')]
  cli_support_src += files('calib_io.c')
  if yaml_dep.found()
    cli_image_deps += [yaml_dep]
  endif
  cli_c_args += ['-DEPR_TOOL_YAML=' + (yaml_dep.found() ? '1' : '0')]
  # Host threads for match (tools/cli_thread.c); without them, serial.
  threads_dep = dependency('threads', required : false)
  cli_c_args += ['-DEPR_TOOL_THREADS=' + (threads_dep.found() ? '1' : '0')]
  cli_support_src += files('cli_thread.c', 'cli_gray.c')
  if threads_dep.found()
    cli_image_deps += [threads_dep]
  endif
  epirect_exe = executable('epirect',
    files('epirect.c',
          'cmd_selftest.c', 'cmd_fundamental.c', 'cmd_rectify.c', 'cmd_warp.c',
          'cmd_bench.c', 'cmd_synth.c', 'cmd_rotate.c', 'cmd_interpolate.c', 'cmd_match.c', 'cmd_undistort.c') + cli_support_src,
    c_args : cli_c_args,
    dependencies : [epirect_dep, m_dep] + cli_image_deps, install : true)
  # End-to-end CLI tests (host): tools/tests/.
  subdir('tests')
endif
