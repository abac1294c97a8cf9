add_library(spam_sph INTERFACE)
target_include_directories(spam_sph INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spam_sph INTERFACE spam_core)
target_link_libraries(spam_sph INTERFACE spam_materials)
