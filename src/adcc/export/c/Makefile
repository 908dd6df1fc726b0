# Builds the exported servos with cc alone: the static library libadcc_servo.a and a demo.
#   make                  double
#   make REAL=-DADCC_FLOAT float
# -ffp-contract=off: no fused multiply-add, so that in double the servo gives the simulator's
# torques step for step.
CC ?= cc
REAL ?=
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -pedantic -ffp-contract=off
OBJS = adcc_servo.o adcc_tune.o adcc_params.o adcc_sil.o

all: libadcc_servo.a demo

%.o: %.c adcc_servo.h adcc_tune.h adcc_params.h
	$(CC) $(CFLAGS) $(REAL) -c -o $@ $<

libadcc_servo.a: $(OBJS)
	ar rcs $@ $(OBJS)

demo: demo.c libadcc_servo.a
	$(CC) $(CFLAGS) $(REAL) -o $@ demo.c libadcc_servo.a -lm

clean:
	rm -f $(OBJS) libadcc_servo.a demo

.PHONY: all clean
