# The docs stand alone: links, anchors and repository paths in the Markdown pages resolve.
swarmloc_add_test(test_docs SOURCES test_docs_links.cpp)
