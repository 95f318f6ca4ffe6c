/* pty_port.c: UART0's pseudo-terminal, the port a host opens.
 *
 * The slave is reachable through a symlink (made atomically, removed only while it still points
 * at this pty).  Whether a host has the port open is POLLHUP on the master (after our own slave
 * fd is closed); what the host has not read is TIOCINQ on the slave; what it left unread when
 * it closed the port is flushed.  simavr's uart_pty part is not used: it links a fixed
 * /tmp/simavr-uart0 shared by every instance, busy-reads a pty whose host has closed it, and
 * knows nothing of a host coming and going.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include "vu.h"

static void make_link(Pty *p)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.%d.tmp", p->link, (int)getpid());
    unlink(tmp);
    if (symlink(p->slave, tmp) != 0 || rename(tmp, p->link) != 0)
        die(EXIT_BAD_INPUT, "cannot create the link %s -> %s: %s", p->link, p->slave, strerror(errno));
}

void pty_open(Pty *p, const char *link)
{
    int slave;
    copy(p->link, sizeof p->link, link, "link");
    if (openpty(&p->master, &slave, p->slave, NULL, NULL) != 0)
        die(EXIT_FAILED, "cannot create a pseudo-terminal: %s", strerror(errno));
    struct termios tio;
    tcgetattr(slave, &tio);
    cfmakeraw(&tio); /* bytes pass as the sketch sent them: no CR/LF translation, no echo */
    cfsetispeed(&tio, B115200);
    cfsetospeed(&tio, B115200);
    tcsetattr(slave, TCSANOW, &tio);
    close(slave); /* POLLHUP on the master now says whether a host has the port open */
    fcntl(p->master, F_SETFL, fcntl(p->master, F_GETFL) | O_NONBLOCK);
    make_link(p);
}

int pty_host_present(Pty *p)
{
    struct pollfd fd = {p->master, POLLIN, 0};
    poll(&fd, 1, 0);
    if ((fd.revents & POLLIN) && !(fd.revents & POLLHUP)) { /* the host wrote: the sketch ignores input */
        char junk[256];
        while (read(p->master, junk, sizeof junk) > 0) {
        }
    }
    return !(fd.revents & POLLHUP);
}

int pty_unread(Pty *p)
{
    int fd = open(p->slave, O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd < 0)
        return -1;
    int n = -1;
    if (ioctl(fd, TIOCINQ, &n) != 0)
        n = -1;
    close(fd);
    return n;
}

/* Written after the host left, or before it read it: the next host gets a fresh start, as from
 * a USB-serial adapter, not a stale piece of a row. */
void pty_discard(Pty *p)
{
    int fd = open(p->slave, O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd < 0)
        return;
    tcflush(fd, TCIFLUSH);
    close(fd);
}

long pty_write(Pty *p, const unsigned char *data, size_t n)
{
    ssize_t w = write(p->master, data, n);
    return w > 0 ? (long)w : 0;
}

void pty_close(Pty *p)
{
    char target[300];
    ssize_t n = readlink(p->link, target, sizeof target - 1);
    if (n > 0) {
        target[n] = 0;
        if (!strcmp(target, p->slave))
            unlink(p->link);
    }
    close(p->master);
}
