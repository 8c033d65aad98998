# `make package`: the Debian package a hospital's IT installs (README, "Install on a server").
# The binary, the facilities and scenarios under /usr/share/wardfleet, the commented configuration
# /etc/wardfleet/serve.yaml (a conffile), the systemd unit wardfleet-serve.service, and the
# maintainer scripts that create the service's user. Runtime dependencies are computed by
# dpkg-shlibdeps from the binary (CPACK_DEBIAN_PACKAGE_SHLIBDEPS), not listed by hand.

install(TARGETS wardfleet RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/facilities/ DESTINATION share/wardfleet/facilities
        FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/ DESTINATION share/wardfleet/scenarios
        FILES_MATCHING PATTERN "*.yaml")
install(FILES ${PROJECT_SOURCE_DIR}/packaging/serve.yaml DESTINATION /etc/wardfleet)
install(FILES ${PROJECT_SOURCE_DIR}/packaging/cyclonedds-loopback.xml DESTINATION share/wardfleet)
install(FILES ${PROJECT_SOURCE_DIR}/packaging/wardfleet-serve.service
        DESTINATION lib/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs/cli.md
              ${PROJECT_SOURCE_DIR}/docs/server.md ${PROJECT_SOURCE_DIR}/docs/jobs.md
              ${PROJECT_SOURCE_DIR}/docs/facility-format.md
        DESTINATION share/doc/wardfleet)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME wardfleet)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "fleet coordination server for hospital beds and material carts")
set(CPACK_PACKAGE_DESCRIPTION
    "wardfleet coordinates a fleet of indoor hospital robots over DDS: it localises them from \
ceiling sensor nodes, plans their routes, runs one model predictive controller per robot and \
carries out patient transfers and material jobs from a durable job store.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # wardfleet_<version>_amd64.deb
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "wardfleet developers <wardfleet@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# What the maintainer scripts call (adduser); the libraries come from dpkg-shlibdeps.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/packaging/conffiles ${PROJECT_SOURCE_DIR}/packaging/postinst
    ${PROJECT_SOURCE_DIR}/packaging/prerm ${PROJECT_SOURCE_DIR}/packaging/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_STRIP_FILES TRUE)
include(CPack)
