# DEM verification tests (issue 3). Each TEST is one ctest entry.
basalt_add_test(test_dem_collision SOURCES test_collision.cpp LIBS basalt_dem)
basalt_add_test(test_dem_base SOURCES test_base.cpp LIBS basalt_dem)
basalt_add_test(test_dem_conservation SOURCES test_conservation.cpp LIBS basalt_dem)
basalt_add_test(test_dem_incline SOURCES test_incline.cpp LIBS basalt_dem)
basalt_add_test(test_dem_periodic SOURCES test_periodic.cpp LIBS basalt_dem)
basalt_add_test(test_dem_checkpoint SOURCES test_checkpoint.cpp LIBS basalt_dem)
basalt_add_test(test_dem_energy SOURCES test_energy.cpp LIBS basalt_dem)
basalt_add_test(test_dem_protocols SOURCES test_protocols.cpp LIBS basalt_dem)
