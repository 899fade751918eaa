install(FILES 70-swarmloc.rules DESTINATION lib/udev/rules.d COMPONENT udev)
