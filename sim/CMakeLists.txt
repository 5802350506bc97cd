# simip::assets — a user's mesh files (Assimp), their convex parts (Bullet's hull computer, a
# solid decomposition, Bullet's HACD) and what their geometry affords; no world, no GL.
add_library(simip_assets
  assets/convex.cc
  assets/mesh_file.cc
  assets/mesh_model.cc
  assets/rest_poses.cc
  assets/solid.cc
)
add_library(simip::assets ALIAS simip_assets)
target_link_libraries(simip_assets PUBLIC simip::core PRIVATE assimp::assimp ${HACD_LIBRARY}
                      ${BULLET_LIBRARIES})
target_include_directories(simip_assets SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_compile_definitions(simip_assets PRIVATE ${BULLET_DEFINITIONS})
simip_target_defaults(simip_assets)

# simip::spec — what a scene is (assets, scene files, random scenes); no Bullet, no GL.
add_library(simip_spec
  spec/asset.cc
  spec/box_geometry.cc
  spec/packability.cc
  spec/distractors.cc
  spec/random_scene.cc
  spec/scene_spec.cc
)
add_library(simip::spec ALIAS simip_spec)
target_link_libraries(simip_spec PUBLIC simip::core simip::assets)
target_compile_definitions(simip_spec PRIVATE SIMIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
simip_target_defaults(simip_spec)

# simip::import — `simip assets import`: a single-link URDF (urdfdom) or a bare mesh to an asset.
find_package(urdfdom REQUIRED)
add_library(simip_import assets/import.cc)
add_library(simip::import ALIAS simip_import)
target_link_libraries(simip_import PUBLIC simip::spec PRIVATE urdfdom::urdfdom_model)
simip_target_defaults(simip_import)

if(SIMIP_FUZZ_ONLY)
  return()
endif()

# simip::sim — the Bullet world and the OSMesa renderer.
add_library(simip_sim
  dataset/bop.cc
  dataset/coco.cc
  dataset/dataset_spec.cc
  dataset/generator.cc
  dataset/merge.cc
  physics/executor.cc
  physics/judge.cc
  physics/world.cc
  physics/world_gripper.cc
  render/capture.cc
  render/gl_api.cc
  render/mesh.cc
  render/ipm.cc
  render/look.cc
  render/renderer.cc
  render/renderer_look.cc
)
add_library(simip::sim ALIAS simip_sim)
# Mesa is loaded when the first Renderer is made (render/gl_api.h): its headers only here.
target_link_libraries(simip_sim PUBLIC simip::spec PRIVATE ${BULLET_LIBRARIES} ${CMAKE_DL_LIBS})
target_include_directories(simip_sim SYSTEM PRIVATE ${OSMESA_INCLUDE_DIRS})
target_include_directories(simip_sim SYSTEM PUBLIC ${BULLET_INCLUDE_DIRS})
target_compile_definitions(simip_sim PRIVATE GL_GLEXT_PROTOTYPES)
simip_target_defaults(simip_sim)
