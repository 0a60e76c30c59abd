# tools/vm: a real vcan for the tests and the demo, on the host when it can
# give one, otherwise in a small qemu VM (tools/vm/README.md).  Other
# fragments run their bus-level commands through $(VCAN_RUN) -- CMD ARGS.

VCAN_RUN := $(CURDIR)/tools/vcan-run

.PHONY: vm-check vm-prepare vm-clean

# Self-test: bring vcan0 up (host or VM) and time a CAN_RAW round trip.
vm-check:
	PYTHON=$(PYTHON) $(VCAN_RUN) --check

# Fetch the kernel and build the initramfs now rather than on first use.
vm-prepare:
	tools/vm/prepare.sh $(CURDIR)/build/vm

vm-clean:
	rm -rf build/vm
