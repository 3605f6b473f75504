# The GL backend (EGL and OSMesa contexts): buffers, orientation, projection, agreement with Embree, golden images.
if(TARGET occ_render AND TARGET occ_exports)
  occ_add_test(test_render_gl
    SOURCES render_gl_fixtures.cpp test_gl_backend.cpp test_gl_shaders.cpp test_backend_agreement.cpp test_gl_golden.cpp test_sun_camera.cpp
            test_clip_culling.cpp test_gl_context.cpp
    LIBS occ_render occ_exports occ_scenes TIMEOUT 120)
endif()
