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

if cmocka_dep.found()
  foreach t : test_modules
    if fs.exists('test_' + t + '.c')
      exe = executable('test_' + t, 'test_' + t + '.c', testutil,
        dependencies : [epirect_dep, cmocka_dep])
      test(t, exe, timeout : 300)
    endif
  endforeach
endif

