compctl_library(compctl_sims sims)
# Box2D stays private: no header of sims/ includes it, so users of compctl never see it.
target_link_libraries(compctl_sims PUBLIC compctl_core PRIVATE box2d::box2d)
