# Unit tests: one cmocka file per module (host); the target self-test
# (selftest.c) runs the known-answer vectors on host and Cortex-M4.
if cross_build
  cmocka_dep = dependency('', required : false)  # no cmocka on bare metal
else
  cmocka_dep = dependency('cmocka', required : get_option('tests'))
endif

testutil = files('testutil.c')

# Known-answer vectors, one kat_<module>.c per module: all of them compiled
# into the self-test, which runs a module's vectors under HAVE_KAT_<MODULE>.
kat_sources = files('kat_status.c', 'kat_mat3.c', 'kat_svd.c', 'kat_rotation.c',
                    'kat_min_rotation.c', 'kat_fundamental.c', 'kat_rectify.c',
                    'kat_remap.c', 'kat_features.c', 'kat_lens.c')
kat_args = ['-DHAVE_KAT_STATUS', '-DHAVE_KAT_MAT3', '-DHAVE_KAT_SVD', '-DHAVE_KAT_ROTATION',
            '-DHAVE_KAT_MIN_ROTATION', '-DHAVE_KAT_FUNDAMENTAL', '-DHAVE_KAT_RECTIFY',
            '-DHAVE_KAT_REMAP', '-DHAVE_KAT_FEATURES', '-DHAVE_KAT_LENS']

if cmocka_dep.found()
  # One line per module test: its name and sources. A test that #includes
  # its kat_<module>.c (to reach static vectors) must not link it again.
  unit_tests = [
    ['status',       ['test_status.c', 'kat_status.c']],
    ['mat3',         ['test_mat3.c']],                  # #includes kat_mat3.c
    ['svd',          ['test_svd.c']],                   # #includes kat_svd.c
    ['rotation',     ['test_rotation.c', 'kat_rotation.c']],
    ['min_rotation', ['test_min_rotation.c', 'kat_min_rotation.c']],
    ['fundamental',  ['test_fundamental.c', 'kat_fundamental.c']],
    ['rectify',      ['test_rectify.c', 'kat_rectify.c']],
    ['remap',        ['test_remap.c']],                 # #includes kat_remap.c
    ['features',     ['test_features.c', 'kat_features.c', 'features_ref.c']],
    ['features_kernels', ['test_features_kernels.c']],
    ['features_spread', ['test_features_spread.c']],
    ['features_ambiguity', ['test_features_ambiguity.c']],
    ['lens',         ['test_lens.c', 'kat_lens.c']],
    ['stereo',       ['test_stereo.c']],
  ]
  foreach t : unit_tests
    exe = executable('test_' + t[0], t[1], testutil,
      dependencies : [epirect_dep, cmocka_dep])
    test(t[0], exe, timeout : 300)
  endforeach

  # The remap's code paths for 32-bit scalar cores (Cortex-M4: the scalar
  # RGB8/RGBA8 sampler, EPR_REMAP_STAGED=0, the 32-bit-limb high product,
  # EPR_REMAP_NO_INT128, no SIMD kernels, EPR_REMAP_NO_SIMD) compiled on the
  # host too, so the unit tests, the golden CRCs and the sanitizers see them,
  # not only the qemu self-test.
  m4paths_lib = static_library('epirect_m4paths', epr_sources,
    include_directories : [inc, src_inc], dependencies : m_dep,
    c_args : ['-DEPR_REMAP_STAGED=0', '-DEPR_REMAP_NO_INT128', '-DEPR_REMAP_NO_SIMD'])
  m4paths_src = ['test_remap.c', testutil]            # #includes kat_remap.c
  test('remap_m4paths', executable('test_remap_m4paths', m4paths_src,
    include_directories : inc, link_with : m4paths_lib,
    dependencies : [cmocka_dep, m_dep]), timeout : 300)

  # The features' portable code (the Cortex-M4's: scalar FAST, descriptor
  # and Hamming scans, EPR_FEATURES_NO_SIMD) on the host too, golden CRCs
  # and the whole-frame reference included.
  fportable_lib = static_library('epirect_features_portable', epr_sources,
    include_directories : [inc, src_inc], dependencies : m_dep,
    c_args : ['-DEPR_FEATURES_NO_SIMD=1'])
  test('features_portable', executable('test_features_portable',
    ['test_features.c', 'kat_features.c', 'features_ref.c', testutil],
    include_directories : [inc, src_inc], link_with : fportable_lib,
    c_args : ['-DEPR_FEATURES_NO_SIMD=1'], dependencies : [cmocka_dep, m_dep]), timeout : 300)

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

# Bare metal (Cortex-M) only: a cross Linux target (aarch64) runs the host
# self-test below under the cross file's qemu-user.
if cross_build and host_machine.system() == 'none'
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
