# The host CLI (libpng for image I/O). One file per subcommand.
png_dep = dependency('libpng', required : get_option('tool'))
if png_dep.found()
  cli_support_src = files('cli.c', 'cli_args.c', 'png_io.c', 'image_warp.c')
  epirect_exe = executable('epirect',
    files('epirect.c',
          'cmd_selftest.c', 'cmd_fundamental.c', 'cmd_rectify.c', 'cmd_warp.c',
          'cmd_bench.c', 'cmd_synth.c', 'cmd_rotate.c', 'cmd_interpolate.c', 'cmd_match.c') + cli_support_src,
    dependencies : [epirect_dep, png_dep, m_dep], install : true)
  # End-to-end CLI tests (host): tools/tests/.
  subdir('tests')
endif
