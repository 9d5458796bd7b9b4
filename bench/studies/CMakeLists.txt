# The studies as library calls (compare); the compctl program is a thin layer over them.
compctl_library(compctl_studies studies)
target_link_libraries(compctl_studies PUBLIC compctl_core compctl_optimizers compctl_tasks)
install(TARGETS compctl_studies EXPORT compctlTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
