swarmloc_add_test(test_accuracy SOURCES test_accuracy.cpp LIBS swarmloc_accuracy)

# Plugins loaded by name through the loader: the plugin libraries must be built first.
swarmloc_add_test(test_accuracy_plugins SOURCES test_accuracy_plugins.cpp
  LIBS swarmloc_accuracy swarmloc_plugin_host)
foreach(plugin joint tracker smoother gaussian)
  if(TARGET swarmloc_estimator_${plugin})
    add_dependencies(test_accuracy_plugins swarmloc_estimator_${plugin})
  endif()
endforeach()
