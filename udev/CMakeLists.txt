file(GLOB _rules ${CMAKE_CURRENT_SOURCE_DIR}/*.rules)
if(_rules)
  install(FILES ${_rules} DESTINATION lib/udev/rules.d COMPONENT udev)
endif()
