project('epirect', 'c',
  version : '0.1.0',
  license : 'MIT',
  meson_version : '>= 0.63',
  default_options : ['c_std=c99', 'warning_level=3', 'werror=true', 'buildtype=release',
                     'default_library=both'])

cc = meson.get_compiler('c')
# Same floating-point results on every target: no fused multiply-add contraction.
add_project_arguments('-ffp-contract=off', language : 'c')
cross_build = meson.is_cross_build()
if cross_build
  # Per-function sections so the firmware link drops what it does not call,
  # and stack-usage files for the README's worst-case figure.
  add_project_arguments('-ffunction-sections', '-fdata-sections', '-fstack-usage', language : 'c')
endif

m_dep = cc.find_library('m', required : false)

inc = include_directories('include')
# The internal kernel layer (src/kernel/*.h) for sources in src/ and src/<sub>/.
src_inc = include_directories('src')

epr_headers = files(
  'include/epirect/status.h',
  'include/epirect/mat3.h',
  'include/epirect/svd.h',
  'include/epirect/rotation.h',
  'include/epirect/min_rotation.h',
  'include/epirect/fundamental.h',
  'include/epirect/rectify.h',
  'include/epirect/remap.h',
  'include/epirect/features.h',
  'include/epirect/lens.h',
  'include/epirect/stereo.h',
  'include/epirect/epirect.h',
)

epr_sources = files(
  'src/status.c',
  'src/mat3.c',
  'src/svd.c',
  'src/rotation.c',
  'src/min_rotation.c',
  'src/fundamental.c',
  'src/rectify.c',
  'src/kernel/kernel.c',
  'src/kernel/homography.c',
  'src/kernel/lens.c',
  'src/lens.c',
  'src/stereo.c',
  'src/remap/plan.c',
  'src/remap/homography.c',
  'src/remap/hom_rows.c',
  'src/remap/span_int.c',
  'src/remap/span_double.c',
  'src/remap/sample.c',
  'src/remap/sample_lens.c',
  'src/remap/lens_avx2.c',
  'src/remap/simd.c',
  'src/remap/sample_sse2.c',
  'src/remap/sample_avx2.c',
  'src/remap/sample_avx512.c',
  'src/remap/sample_neon.c',
  'src/remap/sample_dsp.c',
  'src/remap/work.c',
  'src/remap/drivers.c',
  'src/remap/ring.c',
  'src/remap/yuv.c',
  'src/remap/sample_yuv.c',
  'src/remap/span_lens.c',
  'src/features/detect.c',
  'src/features/describe.c',
  'src/features/match.c',
  'src/features/match_popcnt.c',
  'src/features/match_avx2.c',
  'src/features/match_avx512.c',
  'src/features/fast_sse2.c',
  'src/features/describe_sse2.c',
  'src/features/harris_sse2.c',
  'src/features/pyramid_simd.c',
  'src/features/guided.c',
  'src/features/guided_popcnt.c',
  'src/features/guided_avx2.c',
  'src/features/guided_avx512.c',
  'src/features/ambiguity.c',
  'src/features/ambiguity_verdict.c',
  'src/features/refine.c',
  'src/features/refine_avx2.c',
  'src/features/verify.c',
  'src/features/spread.c',
  'src/features/pattern.c',
  'src/features/stream.c',
  'src/features/stream_pool.c',
  'src/features/stream_push.c',
)

if cross_build
  # Firmware links statically; no shared object on a bare-metal target.
  libepirect = static_library('epirect', epr_sources,
    include_directories : [inc, src_inc], dependencies : m_dep, install : true)
else
  libepirect = library('epirect', epr_sources,
    include_directories : [inc, src_inc], dependencies : m_dep,
    version : meson.project_version(), install : true)
endif

install_headers(epr_headers, subdir : 'epirect')

epirect_dep = declare_dependency(link_with : libepirect, include_directories : inc,
  dependencies : m_dep)
meson.override_dependency('epirect', epirect_dep)

pkg = import('pkgconfig')
pkg.generate(libepirect, name : 'epirect',
  description : 'Image reprojection and uncalibrated epipolar rectification for camera firmware',
  subdirs : '.')

subdir('tests')
if not cross_build
  subdir('tools')
endif
# libFuzzer targets (CC=clang, -Dfuzz=enabled): tests/fuzz/.
if not cross_build
  subdir('tests/fuzz')
endif
