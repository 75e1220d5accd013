          <!-- docker/initial-peers.xml (inserted by docker/make-profiles.sh): SPDP multicast
               does not cross the router between the compose networks, so participants also
               announce themselves by unicast to the observer and the controllers, the only
               services not on a common network. Listing the multicast group keeps multicast
               discovery within each network (an explicit list replaces the default one). An
               address without a port expands to the first participant ids' ports. -->
          <initialPeersList>
            <locator><udpv4><address>239.255.0.1</address></udpv4></locator>
            <locator><udpv4><address>172.28.1.20</address></udpv4></locator>
            <locator><udpv4><address>172.28.2.10</address></udpv4></locator>
          </initialPeersList>
