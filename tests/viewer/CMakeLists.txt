# fmp view: the page's loader in node, a real page's data, and the page in headless Chromium.
find_program(FMP_NODE node)
add_test(NAME viewer_loader COMMAND ${FMP_NODE} --test ${PROJECT_SOURCE_DIR}/viewer/test/loader.test.js)
set_tests_properties(viewer_loader PROPERTIES LABELS "unit" TIMEOUT 60)
add_test(NAME viewer_page
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/view_test.sh $<TARGET_FILE:fmp> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/viewer-test)
set_tests_properties(viewer_page PROPERTIES LABELS "unit" TIMEOUT 300 FIXTURES_SETUP viewer_page_written)
add_test(NAME viewer_browser
         COMMAND ${FMP_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/viewer-test)
set_tests_properties(viewer_browser PROPERTIES LABELS "unit" TIMEOUT 300 SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED viewer_page_written)
