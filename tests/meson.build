# Unit tests: one cmocka file per module (host). Files are picked up as their
# modules land; the target self-test (selftest.c) runs on host and Cortex-M4.
fs = import('fs')
if cross_build
  cmocka_dep = dependency('', required : false)  # no cmocka on bare metal
else
  cmocka_dep = dependency('cmocka', required : get_option('tests'))
endif

test_modules = ['status', 'mat3', 'svd', 'rotation', 'min_rotation', 'fundamental',
                'rectify', 'remap']

testutil = files('testutil.c')

# Known-answer vectors (kat_<module>.c): compiled into the self-test once the
# file exists, and linked into test_<module> unless that file #includes its
# kat_<module>.c itself (a second definition would clash).
kat_sources = []
kat_args = []
foreach t : test_modules
  if fs.exists('kat_' + t + '.c')
    kat_sources += files('kat_' + t + '.c')
    kat_args += '-DHAVE_KAT_' + t.to_upper()
  endif
endforeach

if cmocka_dep.found()
  foreach t : test_modules
    if fs.exists('test_' + t + '.c')
      t_sources = ['test_' + t + '.c', testutil]
      if fs.exists('kat_' + t + '.c') and not fs.read('test_' + t + '.c').contains('#include "kat_' + t + '.c"')
        t_sources += 'kat_' + t + '.c'
      endif
      exe = executable('test_' + t, t_sources,
        dependencies : [epirect_dep, cmocka_dep])
      test(t, exe, timeout : 300)
    endif
  endforeach

  # The remap's code paths for 32-bit scalar cores (Cortex-M4: the scalar
  # RGB8/RGBA8 sampler, EPR_REMAP_STAGED=0, and the 32-bit-limb high product,
  # EPR_REMAP_NO_INT128) compiled on the host too, so the unit tests, the
  # golden CRCs and the sanitizers see them, not only the qemu self-test.
  if fs.exists('test_remap.c')
    m4paths_lib = static_library('epirect_m4paths', epr_sources,
      include_directories : inc, dependencies : m_dep,
      c_args : ['-DEPR_REMAP_STAGED=0', '-DEPR_REMAP_NO_INT128'])
    m4paths_src = ['test_remap.c', testutil]
    if fs.exists('kat_remap.c') and not fs.read('test_remap.c').contains('#include "kat_remap.c"')
      m4paths_src += 'kat_remap.c'
    endif
    test('remap_m4paths', executable('test_remap_m4paths', m4paths_src,
      include_directories : inc, link_with : m4paths_lib,
      dependencies : [cmocka_dep, m_dep]), timeout : 300)
  endif

  # The integer span generator's arithmetic (reciprocal, high product,
  # rounding divide) and the double generator's divide-free step, against
  # exact references, with and without the 128-bit product: 2 million random
  # and boundary cases each.
  bits_check = files('../tools/bench/remap_bits_check.c')
  foreach v : [['remap_bits', []], ['remap_bits_no_int128', ['-DEPR_REMAP_NO_INT128']]]
    test(v[0], executable('check_' + v[0], bits_check, include_directories : inc,
      c_args : v[1], dependencies : m_dep), args : ['2'], timeout : 300)
  endforeach
endif

if cross_build
  # Bare-metal ELF for qemu mps2-an386, run through the cross file's exe_wrapper.
  subdir('target')
else
  selftest_exe = executable('selftest', 'selftest.c', kat_sources,
    c_args : kat_args, dependencies : epirect_dep)
  test('selftest', selftest_exe, timeout : 300)
  # Must fail: a failing known-answer check has to reach the exit status.
  selftest_fail_exe = executable('selftest_exit_status', 'selftest.c', kat_sources,
    c_args : kat_args + ['-DSELFTEST_INJECT_FAILURE'], dependencies : epirect_dep)
  test('selftest_exit_status', selftest_fail_exe, should_fail : true, timeout : 300)
  # The README's firmware example (plan once, push rows), checked against the frame driver.
  test('example_firmware', executable('example_firmware', 'example_firmware.c',
    dependencies : epirect_dep))
endif
