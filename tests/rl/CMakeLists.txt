uavmec_add_test(rl_test SOURCES losses_test.cc learner_core_test.cc checkpoint_test.cc off_policy_test.cc
                expert_buffer_test.cc learner_core_robust_test.cc metrics_test.cc checkpoint_atomic_test.cc
                mutation_pins_test.cc update_paths_test.cc actor_kind_test.cc flop_model_test.cc
                LIBS uavmec_rl)
uavmec_add_test(gail_variants_test SOURCES gail_variants_test.cc LIBS uavmec_rl)
if(UAVMEC_BUILD_SLOW_TESTS)
  uavmec_add_test(learning_test SOURCES learning_test.cc LIBS uavmec_learner_lib uavmec_evaluation
                  LABELS slow TIMEOUT 300)
  target_compile_definitions(learning_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
