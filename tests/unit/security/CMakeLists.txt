# DDS Security (docs/security.md): the keystore `skyarm keystore create` makes (two distinct CAs,
# files signed by the permissions CA only, per-role permissions) and the start-up checks of
# common/runtime/security.h. Runs openssl and the skyarm binary; no DDS traffic.
if(NOT SKYARM_WITH_DDS)
  return()
endif()
find_package(OpenSSL REQUIRED)
skyarm_add_test(security_keystore_test SOURCES keystore_test.cpp
  LIBS skyarm_runtime OpenSSL::Crypto LABELS unit TIMEOUT 120)
add_dependencies(security_keystore_test skyarm)
