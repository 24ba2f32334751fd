# The host CLI (libpng for image I/O).
png_dep = dependency('libpng', required : get_option('tool'))
if png_dep.found()
  epirect_exe = executable('epirect', files('epirect.c'),
    dependencies : [epirect_dep, png_dep, m_dep], install : true)
endif
