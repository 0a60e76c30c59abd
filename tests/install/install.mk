# make check-install: tests/install/run.sh (PREFIX/DESTDIR, pkg-config,
# zmpd's config search, uninstall) in its own object tree.  Not repeated in
# the SANITIZE=1 pass: it tests the build, not the code.
# make check-exports: libzmp.so exports exactly the ZMP_API functions of
# lib/include (tests/install/exports.sh; run.sh checks the installed copy).
ifneq ($(SANITIZE),1)
CHECK_TARGETS += check-install check-exports
endif
.PHONY: check-install check-exports
check-install:
	@MAKE="$(MAKE)" bash tests/install/run.sh
check-exports: $(LIBZMP_SO)
	@echo "== exports of $(LIBZMP_SO)"
	@CC="$(CC)" bash tests/install/exports.sh lib/include $(LIBZMP_SO)
